import copy

import pytest
import torch
from rsl_rl.env import VecEnv
from rsl_rl.runners import OnPolicyRunner
from tensordict import TensorDict

import bfc
from bfc.errors import BfcSpecError

from ..conftest import SPECS

SPEC = """env: {id: bfc/PointMass, num_envs: 32, kwargs: {max_episode_length: 20}}
robot: env
barriers:
  - {name: arena, type: exponential, joints: all, bounds: {from: robot, soft_factor: 0.9}, delta: {a: 0.1, b: 10.0}}
  - {name: speed, type: quadratic, indices: [2, 3], bounds: [[-1.0, 1.0]], delta: {a: 0.5}, hdot: finite_difference}
"""

TRAIN_CFG = {
    "num_steps_per_env": 8,
    "save_interval": 1000,
    "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
    "actor": {
        "class_name": "MLPModel",
        "hidden_dims": [16, 16],
        "activation": "elu",
        "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 1.0},
    },
    "critic": {"class_name": "MLPModel", "hidden_dims": [16, 16], "activation": "elu"},
    "algorithm": {"class_name": "PPO", "num_learning_epochs": 1, "num_mini_batches": 2},
}


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "pm.yaml"
    path.write_text(SPEC)
    return path


def test_adapter_implements_the_rsl_rl_interface(spec):
    env = bfc.make_rsl_rl_env(spec)
    assert isinstance(env, VecEnv)
    assert env.num_envs == 32 and env.num_actions == 2 and env.max_episode_length == 20
    obs = env.get_observations()
    assert isinstance(obs, TensorDict) and obs["policy"].shape == (32, 6)
    obs, reward, dones, extras = env.step(torch.zeros(32, 2))
    assert reward.shape == (32,) and dones.shape == (32,) and dones.dtype == torch.bool
    assert extras["time_outs"].shape == (32,)
    log = extras["log"]
    for key in ("step/reward_vanilla", "step/reward_barrier", "step/reward_barrier/arena", "step/h/speed"):
        assert key in log and "/" in key


def test_shaped_reward_is_vanilla_plus_barrier_and_episodes_are_summed(spec):
    shaped = bfc.make_rsl_rl_env(spec, shaping=True)
    vanilla = bfc.make_rsl_rl_env(spec, shaping=False)
    torch.manual_seed(0)
    actions = [torch.rand(32, 2) * 2 - 1 for _ in range(25)]
    sums = torch.zeros(32)
    episode_logs = []
    for a in actions:
        _, r_s, dones, extras = shaped.step(a)
        _, r_v, _, extras_v = vanilla.step(a)
        log = extras["log"]
        barrier = log["step/reward_barrier"]
        assert torch.allclose(r_s.mean(), r_v.mean() + barrier, atol=1e-5)
        assert torch.allclose(extras_v["log"]["step/reward_barrier"], barrier)  # vanilla logs the same barrier
        sums += r_s
        if dones.any():
            episode_logs.append((log, sums[dones].clone()))
            sums[dones] = 0.0
    assert episode_logs, "20-step episodes must finish within 25 steps"
    log, expected = episode_logs[0]
    shaped_episode = log["episode/reward_vanilla"] + log["episode/reward_barrier"]
    assert torch.allclose(shaped_episode, expected, atol=1e-4)
    assert torch.allclose(
        log["episode/reward_barrier"], log["episode/reward_barrier/arena"] + log["episode/reward_barrier/speed"]
    )


def test_episode_rows_give_the_barriers_share_of_the_per_step_reward_magnitude(spec):
    shaped, vanilla = bfc.make_rsl_rl_env(spec, shaping=True), bfc.make_rsl_rl_env(spec, shaping=False)
    rows = {"shaped": [], "vanilla": []}
    shaped.episode_sink, vanilla.episode_sink = rows["shaped"].extend, rows["vanilla"].extend
    torch.manual_seed(0)
    abs_barrier, abs_task = torch.zeros(32), torch.zeros(32)
    for _ in range(20):  # the 20-step episodes all end on the last step
        a = torch.rand(32, 2) * 2 - 1
        r_s, r_v = shaped.step(a)[1], vanilla.step(a)[1]
        abs_barrier += (r_s - r_v).abs()  # the same states, so the difference is each env's r_BF
        abs_task += r_v.abs()
    expected = abs_barrier / abs_task
    for name, got in rows.items():  # vanilla logs the barrier it does not train on
        assert sorted(r["env"] for r in got) == list(range(32))
        share = torch.tensor([r["barrier_share"] for r in sorted(got, key=lambda r: r["env"])])
        assert torch.allclose(share, expected, rtol=1e-4), name


def test_barrier_is_evaluated_on_the_state_reached_not_the_reset_state(spec):
    env = bfc.make_rsl_rl_env(spec)
    compiled_barrier = env.barrier
    for _ in range(19):
        env.step(torch.ones(32, 2))
    prev = env.get_observations()["policy"].clone()
    inner = env.env
    saved = (inner.pos.clone(), inner.vel.clone())
    _, reward, dones, extras = env.step(torch.ones(32, 2))
    assert dones.all() and extras["time_outs"].all()
    # Recompute the final observation by hand from the saved state.
    vel = saved[1] + inner.dt * (1.0 - 0.5 * saved[1])
    pos = saved[0] + inner.dt * vel
    target = prev[:, 4:] + prev[:, :2]  # dx = target - x before the step; the reset drew new targets
    final = torch.cat([pos, vel, target - pos], dim=-1)
    expected = compiled_barrier(final, prev).reward
    assert torch.allclose(reward - torch.exp(-(final[:, 4:] ** 2).sum(-1) / 0.25), expected, atol=1e-4)


def test_rsl_rl_ppo_trains_a_few_iterations(spec):
    env = bfc.make_rsl_rl_env(spec)
    cfg = copy.deepcopy(TRAIN_CFG)
    runner = OnPolicyRunner(env, copy.deepcopy(cfg), log_dir=None, device="cpu")
    runner.learn(2)
    assert cfg == TRAIN_CFG  # we handed rsl-rl a copy; ours is untouched
    with torch.no_grad():
        obs = env.get_observations()
        assert torch.isfinite(runner.alg.actor(obs)).all()


def test_gymnasium_env_is_refused_by_the_rsl_rl_factory():
    with pytest.raises(BfcSpecError, match="not one"):
        bfc.make_rsl_rl_env(SPECS / "cartpole/quadratic.yaml")
