# bfc/HalfCheetah-v5 (Gymnasium's HalfCheetah-v5 batched: same XML, obs, reward, reset noise, frame skip 5,
# 1000 steps) trained by rsl-rl PPO, with an exponential barrier on every actuated joint angle: bounds from the
# env's own MuJoCo model (jnt_range), observation indices as bfc resolves them for HalfCheetah-v5. The root
# joints (rootx, rootz, rooty) are unactuated and unlimited, so they are left out. weight: auto scales the
# barrier to 0.1 of the task reward under random actions; hdot: difference is the unbiased dh/dt (its sum over
# an episode is h_T - h_0).
# clip_actions: true clips actions to ctrlrange [-1, 1] before the env (SB3 does so for its PPO; rsl-rl's
# Gaussian policy is unbounded, and Gymnasium would charge the control cost on the unclipped action).
env: {id: bfc/HalfCheetah-v5, num_envs: 256, kwargs: {clip_actions: true}}
robot: env
barriers:
  - name: joint_angles
    type: exponential
    joints: ["b*", "f*"]
    bounds: {from: robot, soft_factor: 1.0, margin: 0.0}
    delta: {a: 0.1, b: 10.0}
    gamma: 1.0
    weight: auto
    hdot: difference
    nominal_check: error
# PPO hyperparameters from Brax's published HalfCheetah PPO (google/brax, notebooks/training.ipynb:
# num_timesteps 50M, unroll_length 20, batch_size 512, num_minibatches 32, num_updates_per_batch 8,
# discounting 0.95, learning_rate 3e-4, entropy_cost 1e-3, normalize_observations, reward_scaling 1; Brax PPO
# defaults: gae_lambda 0.95, clipping_epsilon 0.3, vf_loss_coefficient 0.5, no gradient clipping, networks
# policy 4 x 32 / value 5 x 256 swish). Mapped to rsl-rl with the same samples per update and per gradient
# step: one iteration = 512 x 32 unrolls x 20 steps = 327,680 env steps = 256 envs x 1280 steps, 8 epochs of
# 32 mini-batches (10,240 transitions each). Brax's tanh-squashed Gaussian becomes rsl-rl's Gaussian with
# init_std 0.7 (Brax's initial softplus(0) + 0.001) and the clipping above; max_grad_norm 1e6 stands for
# Brax's none.
trainer:
  algo: rsl_rl.ppo
  num_envs: 256
  timesteps: 50000000
  checkpoint_every: 1638400
  eval_every: 1638400
  eval_episodes: 10
  hyperparameters:
    num_steps_per_env: 1280
    actor:
      hidden_dims: [32, 32, 32, 32]
      activation: swish
      obs_normalization: true
      distribution_cfg: {class_name: GaussianDistribution, init_std: 0.7}
    critic:
      hidden_dims: [256, 256, 256, 256, 256]
      activation: swish
      obs_normalization: true
    algorithm:
      num_learning_epochs: 8
      num_mini_batches: 32
      clip_param: 0.3
      gamma: 0.95
      lam: 0.95
      value_loss_coef: 0.5
      entropy_coef: 0.001
      learning_rate: 3.0e-4
      max_grad_norm: 1.0e+6
      schedule: fixed
