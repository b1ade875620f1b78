# CartPole with a quadratic barrier on the pole angle (Nilaksh et al., ICRA 2024, Sec. IV-A).
# phi = 12 deg = 0.2095 rad is CartPole-v1's own failure angle. With gamma = 1 and analytic hdot
# this is exactly the paper's closed form:  r' = 1 + a * ((phi^2 - theta^2) - 2 * theta * omega).
# Not the paper's setup: Gymnasium's discrete CartPole-v1 (+-10 N bang-bang, 12 deg termination), trained by PPO,
# where a constant-magnitude force cannot save energy by avoiding extreme actions. The paper's setup is
# specs/cartpole/continuous-{quadratic,exponential}.yaml (results/cartpole-continuous/).
env: CartPole-v1
barriers:
  - name: pole_angle
    type: quadratic
    indices: [2]            # theta (CartPole observation: x, x_dot, theta, theta_dot)
    velocity_indices: [3]   # theta_dot, for the analytic dh/dt
    bounds: [[-0.2095, 0.2095]]
    delta: {a: 1.0}
    gamma: 1.0
    hdot: analytic
# PPO with rl-baselines3-zoo's CartPole-v1 hyperparameters (constant learning rate and clip range here).
trainer:
  algo: sb3.ppo
  timesteps: 100000
  num_envs: 8
  checkpoint_every: 20000
  hyperparameters: {n_steps: 32, batch_size: 256, gae_lambda: 0.8, gamma: 0.98, n_epochs: 20, ent_coef: 0.0, learning_rate: 0.001, clip_range: 0.2}
