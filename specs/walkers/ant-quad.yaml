# Ant-v5 with a quadratic barrier on every actuated joint angle, bounds
# from the env's own MuJoCo model (jnt_range), mapped to observation indices by bfc from qpos/qvel addresses.
# Ant-v5 starts with every ankle at 0 rad, outside the model's ankle ranges (30..70 deg in
# magnitude): MuJoCo's soft joint limits push the ankles inside within the first steps. The bundle keeps
# the model's ranges (they are what the simulator enforces) and downgrades the nominal-pose check to a
# warning, which `bfc compile` prints; the first steps of each episode are penalised by the barrier.
env: Ant-v5
robot: env
barriers:
  - name: joint_angles
    type: quadratic
    joints: all
    bounds: {from: robot, soft_factor: 1.0, margin: 0.0}
    # Not screened yet: delta.a = 0.1 and hdot: analytic are the starting point, not a choice the evidence made.
    # The TD3 screen at 60k (results/ant-screen/) ended before vanilla Ant learns (return 239 +- 216), so it could
    # not rank delta; its 150k extension is queued (results/queue.sh, items ant-screen-*). On HalfCheetah the
    # screen chose a = 0.01 with hdot: difference (specs/walkers/halfcheetah-exp.yaml).
    delta: {a: 0.1}
    gamma: 1.0
    hdot: analytic
    nominal_check: warn
# TD3 as in the paper; hyperparameters from rl-baselines3-zoo (MuJoCo TD3: 10k random warm-up steps, Gaussian
# exploration noise 0.1, SB3 defaults otherwise: lr 1e-3, batch 256, net [400, 300]).
trainer:
  algo: sb3.td3
  timesteps: 1000000
  checkpoint_every: 10000
  action_noise: 0.1
  hyperparameters: {learning_starts: 10000, batch_size: 256, learning_rate: 0.001, buffer_size: 1000000}
