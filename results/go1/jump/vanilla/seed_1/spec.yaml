# Go1 jump tracking (jumping to a commanded trunk height), shaped with an exponential barrier on all 12 joint angles.
# The env, barrier and trainer follow the CPU recipe of velocity-exp.yaml (issue 15): 512 envs, [256, 128, 64]
# networks, the same budget, so the three tasks compare at one budget. The task's own commands and reward
# terms are the env's defaults (bfc.envs.go1.tasks).
# Bounds: the intersection of the three published Go1 limit tables (URDF, MJCF, SDK; see
# robots/go1/README.md). The task reward is scaled by dt (legged_gym style), so the barrier is too; weight: auto
# scales it to 0.1 of the task reward's magnitude under a random-action probe (at weight 1 its gamma * h alone
# is close to the whole task reward), and hdot: difference is the unbiased rate.
env: {id: bfc/Go1-Jump, num_envs: 512}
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
