# Humanoid-v5 with an exponential barrier on every actuated joint angle, bounds
# from the env's own MuJoCo model (jnt_range), mapped to observation indices by bfc from qpos/qvel addresses.
# Humanoid-v5 starts with the knees at 0 rad, 2 deg outside the knee range [-160, -2] deg. The
# bundle widens every bound by 0.05 rad (margin: -0.05) so the standing pose is inside.
env: Humanoid-v5
robot: env
barriers:
  - name: joint_angles
    type: exponential
    joints: all
    bounds: {from: robot, soft_factor: 1.0, margin: -0.05}
    delta: {a: 0.1, b: 10.0}
    gamma: 1.0
    hdot: analytic
    nominal_check: error
trainer: {algo: sb3.td3}
