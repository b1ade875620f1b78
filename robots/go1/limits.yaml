# Unitree Go1 joint position limits (rad), by published source, and the box bfc uses by default.
# Source of every figure: /work/shared/robots/go1-facts.md (see README.md in this folder).
#   urdf: Unitree's own Go1 URDF            -> carried by go1.urdf
#   mjcf: MuJoCo Menagerie unitree_go1      -> carried by go1.xml
#   sdk:  unitree_legged_sdk go1_const.h    -> what the real robot's firmware-side constants allow
# intersection = per joint (max of the lowers, min of the uppers): where every source agrees the joint may go.
# Same limits for all four legs (FR, FL, RR, RL); each entry is [lower, upper].
sources:
  urdf:
    hip: [-0.8029, 0.8029]
    thigh: [-1.0472, 4.1888]
    calf: [-2.6965, -0.9163]
  mjcf:
    hip: [-0.863, 0.863]
    thigh: [-0.686, 4.501]
    calf: [-2.818, -0.888]
  sdk:
    hip: [-1.047, 1.047]
    thigh: [-0.663, 2.966]
    calf: [-2.721, -0.837]
intersection:
  hip: [-0.8029, 0.8029]    # lower: urdf, upper: urdf
  thigh: [-0.663, 2.966]    # lower: sdk,  upper: sdk
  calf: [-2.6965, -0.9163]  # lower: urdf, upper: urdf
