# variant 'exponential' of velocity-exp.yaml
env:
  id: bfc/Go1-Velocity
  num_envs: 512
  kwargs:
    lin_vel_x:
    - 0.0
    - 1.2
    lin_vel_y:
    - 0.0
    - 0.0
    ang_vel_yaw:
    - -0.5
    - 0.5
    reward_scales:
      orientation: -5.0
robot:
- ../../robots/go1/go1.urdf
- ../../robots/go1/go1.xml
- ../../robots/go1/sdk_limits.yaml
shaping: true
scale_by_dt: true
barriers:
- name: joint_angles
  type: exponential
  joints: all
  bounds:
    from: robot
    soft_factor: 0.95
  delta:
    a: 0.1
    b: 10.0
  gamma: 1.0
  weight: auto
  hdot: difference
trainer:
  algo: rsl_rl.ppo
  num_envs: 512
  timesteps: 14745600
  checkpoint_every: 1228800
  eval_every: 2457600
  eval_episodes: 4
  hyperparameters:
    obs_groups:
      actor:
      - policy
      critic:
      - policy
      - privileged
    actor:
      hidden_dims:
      - 256
      - 128
      - 64
    critic:
      hidden_dims:
      - 256
      - 128
      - 64
