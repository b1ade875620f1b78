# variant 'exponential' of velocity-exp.yaml
env:
  id: bfc/Go1-Velocity
  num_envs: 64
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
  hdot: analytic
trainer:
  algo: rsl_rl.ppo
  num_envs: 64
  timesteps: 2000000
  checkpoint_every: 153600
