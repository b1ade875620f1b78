# sweep point delta.a=0.01,delta.b=40,hdot=difference,weight=1 of screened-exp.yaml
env: HalfCheetah-v5
robot: env
barriers:
- name: joint_angles
  type: exponential
  joints:
  - b*
  - f*
  bounds:
    from: robot
    soft_factor: 1.0
    margin: 0.0
  delta:
    a: 0.01
    b: 40.0
  gamma: 1.0
  hdot: difference
  nominal_check: error
  weight: 1.0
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
