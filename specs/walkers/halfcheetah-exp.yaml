# HalfCheetah-v5 with an exponential barrier on every actuated joint angle, bounds
# from the env's own MuJoCo model (jnt_range), mapped to observation indices by bfc from qpos/qvel addresses.
# The root joints (rootx, rootz, rooty) are unactuated and unlimited, so they are left out.
env: HalfCheetah-v5
robot: env
barriers:
  - name: joint_angles
    type: exponential
    joints: ["b*", "f*"]
    bounds: {from: robot, soft_factor: 1.0, margin: 0.0}
    delta: {a: 0.1, b: 10.0}
    gamma: 1.0
    hdot: analytic
    nominal_check: error
trainer: {algo: sb3.td3}
