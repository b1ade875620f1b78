# The paper's Go1 velocity budget on one GPU: velocity-exp.yaml with mujoco-warp physics on the GPU
# (env.backend: warp, needs `pip install "bfc[gpu]"` and a CUDA build of torch), 4096 envs x 2500 rsl-rl
# iterations x 24 steps = 245,760,000 env steps (the paper: 4000 envs x 2500 iterations in Isaac Gym).
# Several GPUs: `bfc train specs/go1/velocity-exp-gpu.yaml --gpus 4` (num_envs is the total, 1024 per GPU).
# Vanilla arm: `bfc compare specs/go1/velocity-exp-gpu.yaml --variants vanilla,exponential`. See docs/scaling.md.
env: {id: bfc/Go1-Velocity, num_envs: 4096, backend: warp}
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
trainer:
  algo: rsl_rl.ppo
  device: cuda
  num_envs: 4096
  timesteps: 245760000
  checkpoint_every: 4915200  # every 50 iterations
