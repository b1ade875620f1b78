# The spec results/halfcheetah-screen ran from: specs/walkers/halfcheetah-quad.yaml as it was at commit 37ee801, before
# the screen's pick became that spec's default. Every point of the screen is this spec with its --param values
# (delta.a, hdot, weight), and the vanilla runs' locks record its barrier, so the screen's queue items read this
# copy: rerunning them finds their runs finished rather than refused as trained from another spec.
# HalfCheetah-v5 with a quadratic barrier on every actuated joint angle, bounds
# from the env's own MuJoCo model (jnt_range), mapped to observation indices by bfc from qpos/qvel addresses.
# The root joints (rootx, rootz, rooty) are unactuated and unlimited, so they are left out.
env: HalfCheetah-v5
robot: env
barriers:
  - name: joint_angles
    type: quadratic
    joints: ["b*", "f*"]
    bounds: {from: robot, soft_factor: 1.0, margin: 0.0}
    delta: {a: 0.1}
    gamma: 1.0
    hdot: analytic
    nominal_check: error
# TD3 as in the paper; hyperparameters from rl-baselines3-zoo (MuJoCo TD3: 10k random warm-up steps, Gaussian
# exploration noise 0.1, SB3 defaults otherwise: lr 1e-3, batch 256, net [400, 300]).
trainer:
  algo: sb3.td3
  timesteps: 1000000
  checkpoint_every: 10000
  action_noise: 0.1
  hyperparameters: {learning_starts: 10000, batch_size: 256, learning_rate: 0.001, buffer_size: 1000000}
