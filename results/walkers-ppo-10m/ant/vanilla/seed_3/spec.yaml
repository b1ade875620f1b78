# bfc/Ant-v5 (Gymnasium's Ant-v5 batched: same XML, obs with contact forces, reward, termination, reset noise,
# frame skip 5, 1000 steps) trained by rsl-rl PPO for 10M steps, with an exponential barrier on every actuated joint
# angle: bounds from the env's own MuJoCo model (jnt_range). The barrier is that of specs/walkers/ppo/ant-exp.yaml
# (weight: auto, a tenth of the task reward under random actions; hdot: difference, the unbiased dh/dt). Ant-v5
# starts with every ankle at 0 rad, outside the model's ankle ranges, so the nominal-pose check only warns.
# clip_actions: true clips actions to ctrlrange [-1, 1] before the env (rsl-rl's Gaussian policy is unbounded).
#
# The training recipe is that of specs/walkers/ppo-10m/halfcheetah-exp.yaml, unchanged: 128 envs x 32 steps =
# 4,096 transitions per update, 5 epochs of 4 mini-batches of 1,024, rsl-rl's adaptive learning rate (3e-4 to
# start, KL target 0.01), gamma 0.99, lambda 0.95, clip 0.2, no entropy bonus, 256 x 256 ReLU networks with
# observation normalisation, initial std 0.1353. The zoo's Ant settings (specs/walkers/ppo/ant-exp.yaml: 64 x 64
# tanh, std 1, 320 gradient steps of 64 per 2,048 transitions) are tuned for 1M steps and cost as much per step
# as the zoo's HalfCheetah mapping. Measured on this machine: see results/walkers-ppo-10m/README.md.
env: {id: bfc/Ant-v5, num_envs: 128, kwargs: {clip_actions: true}}
robot: env
barriers:
  - name: joint_angles
    type: exponential
    joints: all
    bounds: {from: robot, soft_factor: 1.0, margin: 0.0}
    delta: {a: 0.1, b: 10.0}
    gamma: 1.0
    weight: auto
    hdot: difference
    nominal_check: warn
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
