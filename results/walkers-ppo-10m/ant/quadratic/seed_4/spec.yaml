# variant 'quadratic' of ant-exp.yaml
env:
  id: bfc/Ant-v5
  num_envs: 128
  kwargs:
    clip_actions: true
robot: env
barriers:
- name: joint_angles
  type: quadratic
  joints: all
  bounds:
    from: robot
    soft_factor: 1.0
    margin: 0.0
  delta:
    a: 0.1
  gamma: 1.0
  weight: auto
  hdot: difference
  nominal_check: warn
trainer:
  algo: rsl_rl.ppo
  num_envs: 128
  timesteps: 10485760
  checkpoint_every: 1048576
  eval_every: 262144
  eval_episodes: 10
  hyperparameters:
    num_steps_per_env: 32
    actor:
      hidden_dims:
      - 256
      - 256
      activation: relu
      obs_normalization: true
      distribution_cfg:
        class_name: GaussianDistribution
        init_std: 0.1353
    critic:
      hidden_dims:
      - 256
      - 256
      activation: relu
      obs_normalization: true
    algorithm:
      num_learning_epochs: 5
      num_mini_batches: 4
      clip_param: 0.2
      gamma: 0.99
      lam: 0.95
      value_loss_coef: 1.0
      entropy_coef: 0.0
      learning_rate: 0.0003
      schedule: adaptive
      desired_kl: 0.01
      max_grad_norm: 1.0
      use_clipped_value_loss: false
      normalize_advantage_per_mini_batch: false
