# Hopper-v5 with an exponential barrier on every actuated joint angle, bounds
# from the env's own MuJoCo model (jnt_range), mapped to observation indices by bfc from qpos/qvel addresses.
# Hopper-v5 starts with thigh and knee at 0 rad, exactly on the upper limit of their [-150, 0] deg
# ranges (a straight leg against its stop). The bundle widens every bound by 0.05 rad (margin: -0.05) so
# the standing pose is inside. The root joints (rootx, rootz, rooty) are unactuated and left out.
env: Hopper-v5
robot: env
barriers:
  - name: joint_angles
    type: exponential
    joints: ["thigh_joint", "leg_joint", "foot_joint"]
    bounds: {from: robot, soft_factor: 1.0, margin: -0.05}
    delta: {a: 0.1, b: 10.0}
    gamma: 1.0
    hdot: analytic
    nominal_check: error
trainer: {algo: sb3.td3}
