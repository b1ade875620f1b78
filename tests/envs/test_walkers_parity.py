"""The batched walkers against Gymnasium's own v5 envs, step for step (CPU backend, float64 out).

Measured (this machine, MuJoCo 4.0, Gymnasium 1.4): from the same state, solver warm start included, one step
agrees to 0 on observations and to <= 6e-15 on each reward term and the total; over 1000 steps from the same
reset seed and actions, across every termination and auto-reset (Hopper ~46 episodes, Walker2d ~52, Ant ~15,
Humanoid ~41), observations stay bit-identical and rewards within 6e-15. The tests allow 1e-9 everywhere.
Flags agree exactly, with one convention: ``truncated`` excludes ``terminated`` (Gymnasium's ``TimeLimit`` may
set both on step 1000).

Why bit-identical: ``mujoco.batch`` (HalfCheetah, Hopper, Walker2d) runs ``mj_step`` on each env's whole
integration state, warm start included, and Ant and Humanoid, whose contact forces Gymnasium reads after
``mj_rnePostConstraint``, step one ``MjData`` each exactly as Gymnasium does. The one backend that differs by
design is ``mujoco.rollout`` (the Go1's): it starts the solver cold at every call;
:func:`test_rollout_zero_warm_start_stays_within_1e4_over_100_steps` shows the size of that on Hopper.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

import bfc.envs  # noqa: F401 - registers the walkers
from bfc.envs.registry import make_batched_env
from bfc.spec.models import EnvSpec

WALKERS = ("HalfCheetah-v5", "Hopper-v5", "Walker2d-v5", "Ant-v5", "Humanoid-v5")
TOL = 1e-9
TERMS = {"reward_forward": "reward/forward", "reward_ctrl": "reward/ctrl", "reward_survive": "reward/survive"}
TERMS["reward_contact"] = "reward/contact"


def _batched(gym_id: str, num_envs: int = 1, **kwargs: object):
    return make_batched_env(EnvSpec(id=f"bfc/{gym_id}"), num_envs=num_envs, dtype="float64", **kwargs)


def _compare_step(gym_out: tuple, out, row: int = 0) -> None:
    obs, reward, terminated, truncated, info = gym_out
    np.testing.assert_allclose(out.final_obs[row].numpy(), obs, rtol=0, atol=TOL)
    assert abs(float(out.reward[row]) - reward) <= TOL
    for gym_key, key in TERMS.items():
        assert (gym_key in info) == (key in out.log), key
        if gym_key in info:
            assert abs(float(out.log[key][row]) - info[gym_key]) <= TOL, key
    assert abs(float(out.log["x_velocity"][row]) - info["x_velocity"]) <= TOL
    assert bool(out.terminated[row]) == terminated
    assert bool(out.truncated[row]) == (truncated and not terminated)


def _states(gym_id: str, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Physics states ``(qpos, qvel, qacc_warmstart)`` visited by Gymnasium's env under random actions."""
    env = gym.make(gym_id).unwrapped
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    states = []
    while len(states) < count:
        _, _, terminated, _, _ = env.step(rng.uniform(env.action_space.low, env.action_space.high))
        d = env.data
        if rng.random() < 0.3:
            states.append((d.qpos.copy(), d.qvel.copy(), d.qacc_warmstart.copy()))
        if terminated:
            env.reset()
    env.close()
    return states


@pytest.mark.parametrize("gym_id", WALKERS)
def test_one_step_from_any_state_equals_gymnasium(gym_id: str) -> None:
    """Same state, warm start and action: observation, every reward term, total and flags within 1e-9."""
    env = _batched(gym_id)
    env.reset(seed=0)
    reference = gym.make(gym_id)
    reference.reset(seed=0)
    g = reference.unwrapped
    rng = np.random.default_rng(1)
    for k, (qpos, qvel, warmstart) in enumerate(_states(gym_id, 12, seed=2)):
        if k % 3 == 2:  # off the visited states too: perturbed positions and velocities
            qpos = qpos + rng.normal(0.0, 0.02, qpos.shape)
            qvel = qvel + rng.normal(0.0, 0.5, qvel.shape)
        g.set_state(qpos, qvel)
        g.data.qacc_warmstart[:] = warmstart
        env.set_state(torch.tensor([0]), torch.from_numpy(qpos)[None], torch.from_numpy(qvel)[None],
                      torch.from_numpy(warmstart)[None])  # fmt: skip
        action = rng.uniform(g.action_space.low, g.action_space.high)
        _compare_step(reference.step(action), env.step(torch.from_numpy(action)[None]))
    env.close()
    reference.close()


@pytest.mark.parametrize("gym_id", WALKERS)
def test_1000_steps_across_terminations_equal_gymnasium(gym_id: str) -> None:
    """Same reset seed and actions for 1000 steps: the batched env's auto-resets draw Gymnasium's reset noise."""
    env = _batched(gym_id)
    reference = gym.make(gym_id)
    obs, _ = reference.reset(seed=5)
    np.testing.assert_array_equal(env.reset(seed=5)[0].numpy(), obs)
    rng = np.random.default_rng(3)
    low, high = reference.action_space.low, reference.action_space.high
    episodes = 1
    for _ in range(1000):
        action = rng.uniform(low, high)
        gym_out = reference.step(action)
        out = env.step(torch.from_numpy(action)[None])
        _compare_step(gym_out, out)
        if gym_out[2] or gym_out[3]:
            obs, _ = reference.reset()
            np.testing.assert_allclose(out.obs[0].numpy(), obs, rtol=0, atol=TOL)
            episodes += 1
    if gym_id != "HalfCheetah-v5":  # the others fall under random actions: resets were compared too
        assert episodes > 5
    env.close()
    reference.close()


def test_time_out_is_step_1000_as_gymnasiums_time_limit() -> None:
    env = _batched("HalfCheetah-v5")
    reference = gym.make("HalfCheetah-v5")
    reference.reset(seed=0)
    env.reset(seed=0)
    env.episode_length_buf[:] = 998
    reference._elapsed_steps = 998  # the TimeLimit wrapper's counter
    action = np.zeros(6)
    for expected in (False, True):
        gym_out = reference.step(action)
        out = env.step(torch.from_numpy(action)[None])
        assert gym_out[3] is expected and bool(out.truncated[0]) is expected
    assert env.episode_length_buf.tolist() == [0]


@pytest.mark.parametrize("gym_id", ["Hopper-v5", "Ant-v5"])
def test_batched_rows_equal_separate_gymnasium_envs(gym_id: str) -> None:
    """Four envs in one batch (two threads) step as four Gymnasium envs from their own states."""
    n = 4
    env = _batched(gym_id, num_envs=n, nthread=2)
    env.reset(seed=0)
    references = [gym.make(gym_id).unwrapped for _ in range(n)]
    for i, reference in enumerate(references):
        reference.reset(seed=10 + i)
    ids = torch.arange(n)
    qpos = torch.from_numpy(np.stack([r.data.qpos for r in references]))
    qvel = torch.from_numpy(np.stack([r.data.qvel for r in references]))
    env.set_state(ids, qpos, qvel)
    rng = np.random.default_rng(0)
    low, high = references[0].action_space.low, references[0].action_space.high
    alive = np.ones(n, dtype=bool)
    for _ in range(40):
        actions = rng.uniform(low, high, size=(n, len(low)))
        out = env.step(torch.from_numpy(actions))
        for i, reference in enumerate(references):
            gym_out = reference.step(actions[i])
            if alive[i]:
                _compare_step(gym_out, out, row=i)
            alive[i] &= not gym_out[2]
    assert alive.any()
    env.close()


def test_rollout_zero_warm_start_stays_within_1e4_over_100_steps() -> None:
    """``mujoco.rollout`` (the Go1's backend) restarts the solver cold at every call: by design not bit-identical.

    On Hopper (RK4, foot contact) driven by the same actions from the same state, its observations stay within
    1e-4 of Gymnasium's over the first 100 steps (measured: about 1e-8), which is why the walkers use the
    warm-start-carrying backends instead.
    """
    from bfc.envs.mujoco_batched.rollout_cpu import RolloutBackend

    reference = gym.make("Hopper-v5").unwrapped
    reference.reset(seed=0)
    backend = RolloutBackend(reference.model, num_envs=1)
    state = (torch.from_numpy(reference.data.qpos)[None], torch.from_numpy(reference.data.qvel)[None])
    backend.reset(torch.tensor([0]), *state)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(100):
        action = rng.uniform(-1.0, 1.0, 3)
        obs, _, _, _, _ = reference.step(action)  # stepped on after a fall too: the physics is what is compared
        control = np.ascontiguousarray(np.broadcast_to(action, (1, reference.frame_skip, 3)))
        backend.rollout(control, reference.frame_skip)
        ours = np.concatenate([backend.qpos[0, 1:].numpy(), np.clip(backend.qvel[0].numpy(), -10, 10)])
        worst = max(worst, float(np.abs(ours - obs).max()))
    assert 0.0 < worst < 1e-4  # not equal (cold solver starts), but close
    backend.close()
