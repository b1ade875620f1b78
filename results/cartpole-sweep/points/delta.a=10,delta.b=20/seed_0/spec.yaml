# sweep point delta.a=10,delta.b=20 of exponential.yaml
env: CartPole-v1
barriers:
- name: pole_angle
  type: exponential
  indices:
  - 2
  velocity_indices:
  - 3
  bounds:
  - - -0.2095
    - 0.2095
  delta:
    a: 10.0
    b: 20.0
  gamma: 1.0
  hdot: analytic
trainer:
  algo: sb3.ppo
  timesteps: 100000
  num_envs: 8
  checkpoint_every: 20000
  hyperparameters:
    n_steps: 32
    batch_size: 256
    gae_lambda: 0.8
    gamma: 0.98
    n_epochs: 20
    ent_coef: 0.0
    learning_rate: 0.001
    clip_range: 0.2
