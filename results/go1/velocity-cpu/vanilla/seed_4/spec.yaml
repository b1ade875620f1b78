# Go1 velocity tracking with the exponential joint-angle barrier (the paper's Go1 setup).
# CPU walking recipe (issue 15), shared by velocity-vanilla.yaml and velocity-exp.yaml:
# - commands: forward vx in [0, 1.2] m/s, no lateral command, yaw rate in [-0.5, 0.5] rad/s (legged_gym starts
#   its command curriculum at a narrow range too; the full [-1, 1] x [-0.5, 0.5] x [-1, 1] space costs samples
#   a 2-core budget does not have). vx below 0.2 m/s is set to 0 (legged_gym), so some envs learn to stand.
# - reward: legged_gym's velocity terms (tracking 1.0 / 0.5, feet air time 1.0, lin_vel_z -2, ang_vel_xy
#   -0.05, torques -2e-4, dof_acc -2.5e-7, action_rate -0.01, collision -1) plus orientation -5.0 (the value of
#   mujoco_playground's Go1 joystick and legged_gym's flat ANYmal configs): a level trunk early keeps episodes long.
# - domain randomisation and pushes: on (the env's defaults, legged_gym's ranges).
# Bounds: the intersection of the three published Go1 limit tables (URDF, MJCF, SDK; see
# robots/go1/README.md): the range every source agrees the joint may reach. Nominal pose: the env's default
# pose (hip -/+0.1, thigh 0.8/1.0, calf -1.5), which lies inside. The task reward is scaled by dt, so the
# barrier is too (scale_by_dt). weight: auto scales the barrier to 0.1 of the task reward's magnitude under a
# random-action probe (0.046 here): at weight 1 its gamma * h alone (about 1.2 * dt per step deep inside the
# bounds) is close to the whole tracking reward, and the policy learned to stand for it (results/go1/velocity,
# 0.49M steps). hdot: difference is the unbiased rate (the analytic one assumes the state moves at the
# observed joint velocity over the whole step).
env:
  id: bfc/Go1-Velocity
  num_envs: 512
  kwargs:
    lin_vel_x: [0.0, 1.2]
    lin_vel_y: [0.0, 0.0]
    ang_vel_yaw: [-0.5, 0.5]
    reward_scales: {orientation: -5.0}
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
    weight: auto
    hdot: difference
# rsl-rl PPO with legged_gym's / Isaac Lab's legged-robot defaults (24 steps per env per iteration, 5 epochs,
# 4 mini-batches, lr 1e-3 adaptive with KL 0.01, entropy 0.01, ELU, observation normalisation), except the
# network: [256, 128, 64] instead of [512, 256, 128], which made the run 1.55x faster end to end here
# (36,864 steps: 9 s against 14 s on 2 cores): with the larger networks the PPO update took 1.6 s of a 2.95 s
# iteration. 512 envs x 24 steps = 12,288 steps per iteration; 1,200 iterations. The paper used 4000 envs x
# 2500 iterations in Isaac Gym. Measured (velocity, seed 0, two runs side by side on the 2 cores, one each):
# 79 min (vanilla) and 76 min (exponential), about 3.9 s per iteration (collection 2.7 s, update 1.2 s);
# both walk from about iteration 300 on.
trainer:
  algo: rsl_rl.ppo
  num_envs: 512
  timesteps: 14745600
  checkpoint_every: 1228800  # every 100 iterations: a stopped run resumes from here
  eval_every: 2457600
  eval_episodes: 4
  hyperparameters:
    # Asymmetric actor-critic: the critic also reads the env's privileged group (body velocity, trunk height,
    # foot contacts, friction, added mass); the actor, and so the deploy bundle, reads only the 45 observations
    # a Go1 can build. Without it both variants stood still for 200 iterations (tracking_lin_vel 0.008 per
    # step of 0.02); with it both track 0.5 and 1.0 m/s (results/go1/velocity-cpu).
    obs_groups: {actor: [policy], critic: [policy, privileged]}
    actor: {hidden_dims: [256, 128, 64]}
    critic: {hidden_dims: [256, 128, 64]}
