# variant 'quadratic' of halfcheetah-quad.yaml
env: HalfCheetah-v5
robot: env
barriers:
- name: joint_angles
  type: quadratic
  joints:
  - b*
  - f*
  bounds:
    from: robot
    soft_factor: 1.0
    margin: 0.0
  delta:
    a: 0.03
  gamma: 1.0
  hdot: difference
  nominal_check: error
trainer:
  algo: sb3.td3
  timesteps: 1000000
  checkpoint_every: 10000
  action_noise: 0.1
  hyperparameters:
    learning_starts: 10000
    batch_size: 256
    learning_rate: 0.001
    buffer_size: 1000000
