# CartPole as the paper ran it (Nilaksh et al., ICRA 2024, Sec. IV-A): bfc/CartPoleContinuous-v0, a continuous
# force F = 10 N * a, termination only past horizontal or off the track, training starts uniform in +/- 40 deg.
# Exponential barrier on the pole angle (b = 5: b phi = 2.6, h(0) = 0.85 a), bound phi = 30 deg = 0.524 rad:
# the largest start angle a trained vanilla policy recovers from, measured: both vanilla TD3 runs of
# results/cartpole-continuous-phi40/ (seeds 0-1, 100k steps, trained with this spec at phi = 40 deg) keep the
# pole up from every start of the protocol up to +/-30 deg and fall from +/-35 and +/-40 deg (`bfc evaluate`,
# stabilise.recovered). Training starts beyond 30 deg so begin outside the bound, and the barrier pushes back.
# weight 1, the paper's r' = r + dh/dt + gamma h (its CartPole closed form r' = 1 + a((phi^2 - theta^2) - 2 theta
# omega) has no weight), not weight: auto: auto's probe drives CartPole with random actions, the pole falls past
# horizontal within about 34 steps, and the term's mean |r_BF| there (370 for this barrier at a = 1 and weight 1,
# 4.0 for the quadratic) set the weight to 0.0002 (0.018): a barrier worth 0.0002 of the task reward inside the bound,
# i.e. vanilla. hdot: difference is the unbiased dh/dt (sums to h_T - h_0 over an episode).
# a = 0.01, chosen by measurement (TD3 100k): at a = 1 (results/cartpole-continuous-a1, seeds 0-1) the policies
# learn little (eval return 66 and 125 against vanilla's 498) and keep up no start of the protocol; the one-seed
# screen results/cartpole-continuous-screen/exponential gives a = 0.1 eval return 92 and no start kept up, and
# a = 0.01 return 419, 9 of 17 starts kept up (vanilla: 498, 13 of 17). The smaller a, the closer to vanilla:
# falling past horizontal costs sum dh/dt = (h_T - h_0) / dt = -187 a / 0.02 s per episode, 9,350 at a = 1
# against an episode's task reward of at most 500. The quadratic barrier keeps a = 1 (its own spec,
# continuous-quadratic.yaml; `bfc compare ... --arm quadratic=specs/cartpole/continuous-quadratic.yaml`).
env: bfc/CartPoleContinuous-v0
barriers:
  - name: pole_angle
    type: exponential
    indices: [2]
    velocity_indices: [3]
    bounds: [[-0.524, 0.524]]
    delta: {a: 0.01, b: 5.0}
    gamma: 1.0
    weight: 1.0
    hdot: difference
# TD3 as in the paper; rl-baselines3-zoo's TD3 Pendulum-v1 settings (gamma 0.98, lr 1e-3, Gaussian noise 0.1,
# train_freq 1), with a shorter random warm-up (5k steps) and net [256, 256] (zoo: [400, 300]) so that 15 runs
# fit a 2-core machine. Budget: one vanilla run (seed 0, 2026-12-16) had a deterministic eval return of 60-140
# (of 500) at 30k steps and about 500 from 50k-76k steps on, so 100k. Periodic evaluation every 5k steps
# feeds the time-to-target curves.
trainer:
  algo: sb3.td3
  timesteps: 100000
  checkpoint_every: 10000
  action_noise: 0.1
  eval_every: 5000
  eval_episodes: 5
  hyperparameters: {learning_starts: 5000, batch_size: 256, learning_rate: 0.001, gamma: 0.98, buffer_size: 200000}
  policy_kwargs: {net_arch: [256, 256]}
