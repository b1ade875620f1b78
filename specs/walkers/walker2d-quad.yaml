# Walker2d-v5 with a quadratic barrier on every actuated joint angle, bounds
# from the env's own MuJoCo model (jnt_range), mapped to observation indices by bfc from qpos/qvel addresses.
# Walker2d-v5 starts with thighs and knees at 0 rad, exactly on the upper limit of their [-150, 0] deg
# ranges. The bundle widens every bound by 0.05 rad (margin: -0.05) so the standing pose is inside. The
# root joints (rootx, rootz, rooty) are unactuated and left out.
env: Walker2d-v5
robot: env
barriers:
  - name: joint_angles
    type: quadratic
    joints: ["thigh*", "leg*", "foot*"]
    bounds: {from: robot, soft_factor: 1.0, margin: -0.05}
    # Not screened (the paper's walker claims are HalfCheetah, Ant and Humanoid): delta.a = 0.1 and
    # hdot: analytic are the starting point, not a choice the evidence made. On HalfCheetah the TD3 screen
    # chose a = 0.01 with hdot: difference (specs/walkers/halfcheetah-exp.yaml, results/halfcheetah-screen/screen.md).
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
