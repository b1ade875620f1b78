# variant 'quadratic' of continuous-quadratic.yaml
env: bfc/CartPoleContinuous-v0
barriers:
- name: pole_angle
  type: quadratic
  indices:
  - 2
  velocity_indices:
  - 3
  bounds:
  - - -0.524
    - 0.524
  delta:
    a: 1.0
  gamma: 1.0
  weight: 1.0
  hdot: difference
trainer:
  algo: sb3.td3
  timesteps: 100000
  checkpoint_every: 10000
  action_noise: 0.1
  eval_every: 5000
  eval_episodes: 5
  hyperparameters:
    learning_starts: 5000
    batch_size: 256
    learning_rate: 0.001
    gamma: 0.98
    buffer_size: 200000
  policy_kwargs:
    net_arch:
    - 256
    - 256
