# Go1 velocity tracking, shaped with an exponential barrier on all 12 joint angles.
# Bounds: the intersection of the three published Go1 limit tables (URDF, MJCF, SDK; see
# robots/go1/README.md): the range every source agrees the joint may reach. Nominal pose: the env's default
# pose (hip -/+0.1, thigh 0.8/1.0, calf -1.5), which lies inside. The task reward is scaled by dt (legged_gym
# style), so the barrier is too (scale_by_dt), or it would outweigh the task 60:1.
env: {id: bfc/Go1-Velocity, num_envs: 64}
robot: [../../robots/go1/go1.urdf, ../../robots/go1/go1.xml, ../../robots/go1/sdk_limits.yaml]
shaping: true
scale_by_dt: true
barriers:
  - name: joint_angles
    type: exponential
    joints: all
    bounds: {from: robot, soft_factor: 0.95}
    delta: {a: 0.1, b: 10.0}
    gamma: 1.0
    hdot: analytic
# rsl-rl PPO with legged_gym's / Isaac Lab's legged-robot defaults (24 steps per env per iteration, 5 epochs,
# 4 mini-batches, lr 1e-3 adaptive with KL 0.01, entropy 0.01, [512, 256, 128] ELU, observation normalisation).
# The paper used 4000 envs x 2500 iterations in Isaac Gym; 64 envs here suit 2 CPU cores.
trainer:
  algo: rsl_rl.ppo
  num_envs: 64
  timesteps: 2000000
  checkpoint_every: 153600
