"""``hdot: difference`` telescopes on every injection path, and each episode starts from its reset observation.

Over a rollout of several episodes, ``sum_t info["reward_barrier_hdot"] * dt / weight`` must equal
``sum_episodes (h(s_T) - h(s_0))`` with ``s_0`` the reset observation; stepwise, each transition's ``dh/dt * dt``
is the change of ``h`` since the previous observation of the same episode (the reset one on its first step).
"""

import numpy as np
import pytest
import torch
from gymnasium.vector import AutoresetMode

import bfc
from bfc.compiler import compile_spec

CARTPOLE = """\
env: {{id: CartPole-v1, kwargs: {{max_episode_steps: 25}}}}
scale_by_dt: {scale_by_dt}
barriers:
  - name: cart
    type: {kernel}
    indices: [0, 2]
    bounds: [[-2.4, 2.4], [-0.2095, 0.2095]]
    delta: {delta}
    hdot: difference
    gamma: 0.5
    weight: {weight}
"""
DELTAS = {"quadratic": "{a: 1.0}", "exponential": "{a: 0.1, b: 10.0}"}
WEIGHT = 2.5

POINT_MASS = f"""\
env: {{id: bfc/PointMass, num_envs: 8, kwargs: {{max_episode_length: 20}}}}
robot: env
barriers:
  - {{name: arena, type: quadratic, joints: all, bounds: {{from: robot, soft_factor: 0.9}}, delta: {{a: 0.5}},
     hdot: difference, gamma: 0.5, weight: {WEIGHT}}}
  - {{name: speed, type: exponential, indices: [2, 3], bounds: [[-0.3, 0.3]], delta: {{a: 0.1, b: 10.0}},
     hdot: difference, gamma: 2.0, weight: {WEIGHT}}}
"""


def cartpole_spec(tmp_path, kernel="quadratic", scale_by_dt=False):
    path = tmp_path / f"cartpole-{kernel}-{scale_by_dt}.yaml"
    text = CARTPOLE.format(kernel=kernel, delta=DELTAS[kernel], scale_by_dt=str(scale_by_dt).lower(), weight=WEIGHT)
    path.write_text(text)
    return compile_spec(path)


def h_of(barrier, obs):
    """``h`` summed over terms, per row of ``obs`` (or of one observation), as float64 NumPy."""
    if isinstance(obs, torch.Tensor):
        return barrier(obs).h_total.double().numpy()
    obs = np.asarray(obs, dtype=np.float64)
    return barrier(obs[None] if obs.ndim == 1 else obs).h_total


def change_of_h(compiled, hdot):
    """The ``h`` change a logged dh/dt part stands for: ``hdot * dt / (weight * scale)``."""
    scale = compiled.barrier.dt if compiled.resolved.scale_by_dt else 1.0
    return np.asarray(hdot, dtype=np.float64) * compiled.barrier.dt / (WEIGHT * scale)


@pytest.mark.parametrize("scale_by_dt", [False, True])
@pytest.mark.parametrize("kernel", ["quadratic", "exponential"])
def test_gym_wrapper_telescopes_per_episode(tmp_path, kernel, scale_by_dt):
    compiled = cartpole_spec(tmp_path, kernel, scale_by_dt)
    env = bfc.make_env(compiled)
    barrier = env.barrier
    obs, _ = env.reset(seed=0)
    env.action_space.seed(0)
    start = cur = float(h_of(barrier, obs)[0])
    summed = expected = 0.0
    episodes, first_steps, discriminating, last_h = 0, 0, 0, None
    ends = set()
    for _ in range(150):
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert info["h"] == pytest.approx(float(h_of(barrier, obs)[0]), rel=1e-12, abs=1e-12)
        assert info["reward_barrier_gamma_h"] + info["reward_barrier_hdot"] == pytest.approx(info["reward_barrier"])
        change = float(change_of_h(compiled, info["reward_barrier_hdot"]))
        # Each step's difference is against the previous observation of this episode (the reset one at first).
        assert change == pytest.approx(info["h"] - cur, rel=1e-9, abs=1e-12)
        if cur == start:
            first_steps += 1
            if last_h is not None and abs(start - last_h) > 1e-3:
                discriminating += 1  # differencing against the previous episode's end would be caught here
                assert change != pytest.approx(info["h"] - last_h, rel=1e-6, abs=1e-9)
        summed += change
        cur = info["h"]
        if terminated or truncated:
            ends.add("terminated" if terminated else "truncated")
            expected += cur - start
            episodes += 1
            last_h = cur
            obs, _ = env.reset()
            start = cur = float(h_of(barrier, obs)[0])
    expected += cur - start  # the episode still running
    assert episodes >= 4 and first_steps > episodes and discriminating >= 3
    assert ends == {"terminated", "truncated"}, "the rollout must end episodes both ways"
    assert summed == pytest.approx(expected, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_vector_wrapper_telescopes_per_episode_in_every_autoreset_mode(tmp_path, mode):
    compiled = cartpole_spec(tmp_path, "quadratic", scale_by_dt=True)
    envs = bfc.make_vector_env(compiled, num_envs=3, vector_kwargs={"autoreset_mode": mode})
    assert envs.autoreset_mode == mode
    barrier = envs.barrier
    obs, _ = envs.reset(seed=0)
    envs.action_space.seed(0)
    start = h_of(barrier, obs)
    cur = start.copy()
    pending = np.zeros(3, dtype=bool)  # NEXT_STEP: this step is a sub-env's reset step
    summed, expected = np.zeros(3), np.zeros(3)
    episodes = np.zeros(3, dtype=int)
    discriminating = 0
    last_h = np.full(3, np.nan)
    for _ in range(120):
        obs, _, terminated, truncated, info = envs.step(envs.action_space.sample())
        done = terminated | truncated
        reached = np.asarray(obs, dtype=np.float64).copy()
        if mode == AutoresetMode.SAME_STEP:
            for i in np.flatnonzero(done):
                reached[i] = info["final_obs"][i]
        h_reached = h_of(barrier, reached)
        change = change_of_h(compiled, info["reward_barrier_hdot"])
        np.testing.assert_allclose(
            info["reward_barrier_gamma_h"] + info["reward_barrier_hdot"], info["reward_barrier"], rtol=1e-12
        )
        for i in range(3):
            if pending[i]:
                # NEXT_STEP's reset step: not shaped; the reset observation is the new episode's start.
                assert info["reward_barrier"][i] == 0.0 and info["reward_barrier_hdot"][i] == 0.0
                start[i] = cur[i] = h_reached[i]
                pending[i] = False
                continue
            assert info["h"][i] == pytest.approx(h_reached[i], rel=1e-12, abs=1e-12)
            assert change[i] == pytest.approx(h_reached[i] - cur[i], rel=1e-9, abs=1e-12)
            if cur[i] == start[i] and abs(start[i] - last_h[i]) > 1e-3:
                discriminating += 1
                assert change[i] != pytest.approx(h_reached[i] - last_h[i], rel=1e-6, abs=1e-9)
            summed[i] += change[i]
            cur[i] = h_reached[i]
            if done[i]:
                expected[i] += cur[i] - start[i]
                episodes[i] += 1
                last_h[i] = cur[i]
                if mode == AutoresetMode.NEXT_STEP:
                    pending[i] = True
                elif mode == AutoresetMode.SAME_STEP:
                    start[i] = cur[i] = h_of(barrier, obs[i])[0]  # the step returned the reset observation
        if mode == AutoresetMode.DISABLED and done.any():
            obs, _ = envs.reset(options={"reset_mask": done})
            h_reset = h_of(barrier, obs)
            start[done] = cur[done] = h_reset[done]
    expected += np.where(pending, 0.0, cur - start)
    assert (episodes >= 3).all() and discriminating >= 5
    np.testing.assert_allclose(summed, expected, rtol=1e-9, atol=1e-9)


def test_rsl_rl_adapter_telescopes_per_env_and_episode(tmp_path):
    path = tmp_path / "pm.yaml"
    path.write_text(POINT_MASS)
    compiled = compile_spec(path)
    env = bfc.make_rsl_rl_env(compiled)
    barrier = env.barrier
    dt = barrier.dt
    rows = []
    env.episode_sink = rows.extend
    inner = env.env
    inner_step = inner.step
    reached = []

    def recording_step(actions):
        out = inner_step(actions)
        reached.append(out)
        return out

    inner.step = recording_step

    n = env.num_envs
    start = h_of(barrier, env.get_observations()["policy"])
    cur = start.copy()
    expected_rows = []
    summed_log = 0.0
    generator = torch.Generator().manual_seed(0)
    checked_first_steps = 0
    last_final = None
    for t in range(45):
        actions = 2.0 * torch.rand(n, 2, generator=generator) - 1.0
        _, _, dones, extras = env.step(actions)
        out = reached[-1]
        h_final = h_of(barrier, out.final_obs)
        log_hdot = float(extras["log"]["step/reward_barrier_hdot"])
        summed_log += log_hdot * dt / WEIGHT
        # The logged mean is the mean over envs of the change since each env's previous observation.
        assert log_hdot * dt / WEIGHT == pytest.approx(float(np.mean(h_final - cur)), abs=1e-5)
        if t in (20, 40):  # an episode's first step: differenced against the reset observation
            checked_first_steps += 1
            stale = float(np.mean(h_final - last_final))
            assert abs(stale - float(np.mean(h_final - cur))) > 1e-3
        done = dones.numpy()
        for i in np.flatnonzero(done):
            expected_rows.append((int(i), float(h_final[i] - start[i])))
        last_final = h_final
        cur = h_final.copy()
        h_next = h_of(barrier, out.obs)
        start[done] = cur[done] = h_next[done]
    open_episodes = cur - start
    assert checked_first_steps == 2
    assert len(rows) == len(expected_rows) == 2 * n, "20-step episodes: two finish per env in 45 steps"
    for row, (index, delta) in zip(rows, expected_rows, strict=True):
        assert row["env"] == index
        assert row["length"] == 20
        assert row["return_barrier_hdot"] * dt / WEIGHT == pytest.approx(delta, abs=1e-4)
        assert row["return_barrier_gamma_h"] + row["return_barrier_hdot"] == pytest.approx(
            row["return_barrier"], abs=1e-4
        )
    total = sum(delta for _, delta in expected_rows) + float(np.sum(open_episodes))
    assert summed_log * n == pytest.approx(total, abs=1e-3)


def test_vector_partial_reset_mask_keeps_other_pending_autoresets_unshaped(tmp_path):
    """NEXT_STEP: a sub-env done at step t autoresets at t + 1 even if a masked reset in between spared it."""
    compiled = cartpole_spec(tmp_path, "quadratic")
    envs = bfc.make_vector_env(compiled, num_envs=2, vector_kwargs={"autoreset_mode": AutoresetMode.NEXT_STEP})
    envs.reset(seed=0)
    for _ in range(200):
        _, _, terminated, truncated, _ = envs.step(np.array([1, 0]))  # env 0 pushes right and falls first
        done = terminated | truncated
        if done[0] and not done[1]:
            break
    else:
        pytest.fail("env 0 never finished alone")
    obs, _ = envs.reset(options={"reset_mask": np.array([False, True])})  # reset env 1 only
    h_reset_1 = h_of(envs.barrier, obs[1])[0]
    obs, reward, _, _, info = envs.step(np.array([0, 1]))
    assert info["reward_vanilla"][0] == 0.0, "env 0's step is its autoreset"
    # Not shaped: no barrier reward, and no dh/dt across the boundary from the old episode's last observation.
    assert info["reward_barrier"][0] == 0.0 and info["reward_barrier_hdot"][0] == 0.0 and reward[0] == 0.0
    change = change_of_h(compiled, info["reward_barrier_hdot"][1])
    assert change == pytest.approx(info["h"][1] - h_reset_1, rel=1e-9, abs=1e-12)
