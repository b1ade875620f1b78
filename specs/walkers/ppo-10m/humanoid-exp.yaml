# bfc/Humanoid-v5 (Gymnasium's Humanoid-v5 batched: same XML, 348-entry obs, reward, termination, reset noise,
# frame skip 5, 1000 steps) trained by rsl-rl PPO for 10M steps, with an exponential barrier on every actuated joint
# angle: bounds from the env's own MuJoCo model (jnt_range). The barrier is that of
# specs/walkers/ppo/humanoid-exp.yaml (weight: auto, a tenth of the task reward under random actions; hdot:
# difference, the unbiased dh/dt). Humanoid-v5 starts with the knees at 0 rad, 2 deg outside the knee range
# [-160, -2] deg, so every bound is widened by 0.05 rad (margin: -0.05) and the nominal-pose check holds.
# clip_actions: true clips actions to ctrlrange before the env (rsl-rl's Gaussian policy is unbounded).
#
# The training recipe is that of specs/walkers/ppo-10m/halfcheetah-exp.yaml, unchanged, as for Ant. 10M steps is
# the recipe's budget, not a measured plateau for Humanoid: Brax's PPO examples train it for 50M. Its cost on this
# machine is measured in results/walkers-ppo-10m/README.md (Humanoid); the comparison is not queued.

env: {id: bfc/Humanoid-v5, num_envs: 128, kwargs: {clip_actions: true}}
robot: env
barriers:
  - name: joint_angles
    type: exponential
    joints: all
    bounds: {from: robot, soft_factor: 1.0, margin: -0.05}
    delta: {a: 0.1, b: 10.0}
    gamma: 1.0
    weight: auto
    hdot: difference
    nominal_check: error
trainer:
  algo: rsl_rl.ppo
  num_envs: 128
  timesteps: 10485760        # 2,560 updates of 4,096 transitions
  checkpoint_every: 1048576  # a stopped run loses at most about 1M steps
  eval_every: 262144
  eval_episodes: 10
  hyperparameters:
    num_steps_per_env: 32
    actor:
      hidden_dims: [256, 256]
      activation: relu
      obs_normalization: true
      distribution_cfg: {class_name: GaussianDistribution, init_std: 0.1353}
    critic:
      hidden_dims: [256, 256]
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
