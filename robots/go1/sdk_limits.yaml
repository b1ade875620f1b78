# Unitree Go1 joint position limits (rad) as the Unitree legged SDK's constants give them (go1_const.h,
# via /work/shared/robots/go1-facts.md). A bfc limits table: `bfc inspect bounds` reads it like a URDF or an
# MJCF, and a spec can list it among its robot sources to intersect the limits of all of them.
source: unitree_legged_sdk go1_const.h
joints:
  FR_hip_joint: [-1.047, 1.047]
  FR_thigh_joint: [-0.663, 2.966]
  FR_calf_joint: [-2.721, -0.837]
  FL_hip_joint: [-1.047, 1.047]
  FL_thigh_joint: [-0.663, 2.966]
  FL_calf_joint: [-2.721, -0.837]
  RR_hip_joint: [-1.047, 1.047]
  RR_thigh_joint: [-0.663, 2.966]
  RR_calf_joint: [-2.721, -0.837]
  RL_hip_joint: [-1.047, 1.047]
  RL_thigh_joint: [-0.663, 2.966]
  RL_calf_joint: [-2.721, -0.837]
