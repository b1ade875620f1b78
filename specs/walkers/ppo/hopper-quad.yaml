# bfc/Hopper-v5 (Gymnasium's Hopper-v5 batched: same XML, obs, reward, termination, reset noise, frame skip 4,
# 1000 steps) trained by rsl-rl PPO, with a quadratic barrier on every actuated joint angle: bounds from the env's
# own MuJoCo model (jnt_range), observation indices as bfc resolves them for Hopper-v5. Hopper-v5 starts with
# thigh and knee at 0 rad, exactly on the upper limit of their [-150, 0] deg ranges, so every bound is widened
# by 0.05 rad (margin: -0.05). The root joints (rootx, rootz, rooty) are unactuated and left out.
# weight: auto scales the barrier to 0.1 of the task reward under random actions; hdot: difference is the
# unbiased dh/dt (its sum over an episode is h_T - h_0).
# clip_actions: true clips actions to the actuators' ctrlrange before the env (SB3 does so for its PPO; rsl-rl's
# Gaussian policy is unbounded, and Gymnasium would charge the control cost on the unclipped action).
env: {id: bfc/Hopper-v5, num_envs: 256, kwargs: {clip_actions: true}}
robot: env
barriers:
  - name: joint_angles
    type: quadratic
    joints: ["thigh_joint", "leg_joint", "foot_joint"]
    bounds: {from: robot, soft_factor: 1.0, margin: -0.05}
    delta: {a: 0.1}
    gamma: 1.0
    weight: auto
    hdot: difference
    nominal_check: error
# PPO hyperparameters from MuJoCo Playground's published Brax PPO config for the DeepMind Control Suite, whose
# hopper and walker are these bodies (google-deepmind/mujoco_playground, mujoco_playground/config/
# dm_control_suite_params.py, brax_ppo_config: num_timesteps 60M, unroll_length 30, batch_size 1024,
# num_minibatches 32, num_updates_per_batch 16, discounting 0.995, learning_rate 1e-3, entropy_cost 1e-2,
# normalize_observations, reward_scaling 10; Brax PPO defaults: gae_lambda 0.95, clipping_epsilon 0.3,
# vf_loss_coefficient 0.5, no gradient clipping, networks policy 4 x 32 / value 5 x 256 swish).
# rl-baselines3-zoo's tuned Hopper/Walker2d PPO is single-env (512-step rollouts, 32-sample mini-batches)
# and does not carry over to 256 parallel envs; Brax's own Hopper/Walker2d settings are SAC.
# Mapped to rsl-rl with the same samples per update and per gradient step: one iteration = 1024 x 32 unrolls
# x 30 steps = 983,040 env steps = 256 envs x 3840 steps, 16 epochs of 32 mini-batches (30,720 transitions
# each). reward_scaling has no rsl-rl counterpart (advantages are normalised; only the value loss's scale
# changes). Brax's tanh-squashed Gaussian becomes rsl-rl's Gaussian with init_std 0.7 (Brax's initial
# softplus(0) + 0.001) and the clipping above; max_grad_norm 1e6 stands for Brax's none.
trainer:
  algo: rsl_rl.ppo
  num_envs: 256
  timesteps: 60000000
  checkpoint_every: 1966080
  eval_every: 1966080
  eval_episodes: 10
  hyperparameters:
    num_steps_per_env: 3840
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
      num_learning_epochs: 16
      num_mini_batches: 32
      clip_param: 0.3
      gamma: 0.995
      lam: 0.95
      value_loss_coef: 0.5
      entropy_coef: 0.01
      learning_rate: 1.0e-3
      max_grad_norm: 1.0e+6
      schedule: fixed
