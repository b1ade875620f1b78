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
    # delta.a and hdot from the TD3 delta screen (results/halfcheetah-screen/screen.md: 2 seeds x 60k steps per
    # point, weight 1): a = 0.03 with the difference rate had the higher eval return of the two quadratic points,
    # 3,850 +- 639 against a = 0.01's 3,739 +- 770, both below vanilla's 4,112 +- 332, at 1.24 [0.81, 1.95] of
    # vanilla's actuation coefficient. The exponential barrier did better there (specs/walkers/halfcheetah-exp.yaml).
    # The screen ran from screened-quad.yaml there.
    # Confirmed at 150k steps over 5 seeds (results/halfcheetah-td3-150k/report.md): 0.94 [0.65, 1.31] of
    # vanilla's actuation coefficient at an eval return of 6,184 +- 825 against 6,256 +- 637.
    delta: {a: 0.03}
    gamma: 1.0
    hdot: difference
    nominal_check: error
# TD3 as in the paper; hyperparameters from rl-baselines3-zoo (MuJoCo TD3: 10k random warm-up steps, Gaussian
# exploration noise 0.1, SB3 defaults otherwise: lr 1e-3, batch 256, net [400, 300]).
trainer:
  algo: sb3.td3
  timesteps: 1000000
  checkpoint_every: 10000
  action_noise: 0.1
  hyperparameters: {learning_starts: 10000, batch_size: 256, learning_rate: 0.001, buffer_size: 1000000}
