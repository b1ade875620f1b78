import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import bfc
from bfc.barrier import Barrier, BarrierTerm
from bfc.compiler import compile_spec
from bfc.inject.gym import BarrierReward
from bfc.inject.single import SingleObservationBarrier

from ..conftest import SPECS

KEYS = {"reward_vanilla", "reward_barrier", "reward_barrier/pole_angle", "h", "h/pole_angle"}


@pytest.mark.parametrize(
    "spec",
    [
        "cartpole/quadratic.yaml",
        "cartpole/exponential.yaml",
        "walkers/halfcheetah-exp.yaml",
        "walkers/hopper-quad.yaml",
    ],
)
def test_check_env_passes(spec):
    env = bfc.make_env(SPECS / spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # check_env warns that the env is wrapped and about infinite Box bounds
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("shaping", [True, False])
def test_info_keys_and_reward_sum(shaping):
    env = bfc.make_env(SPECS / "cartpole/exponential.yaml", shaping=shaping)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(20):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert set(info) >= KEYS
        assert info["reward_barrier"] == pytest.approx(info["reward_barrier/pole_angle"])
        expected = info["reward_vanilla"] + info["reward_barrier"] if shaping else info["reward_vanilla"]
        assert reward == pytest.approx(expected)
        if terminated or truncated:
            break


def test_vanilla_and_shaped_runs_see_the_same_trajectory():
    """Shaping changes only the reward, never the dynamics: same seed and actions, same observations."""
    runs = []
    for shaping in (True, False):
        env = bfc.make_env(SPECS / "walkers/halfcheetah-quad.yaml", shaping=shaping)
        obs, _ = env.reset(seed=7)
        rng = np.random.default_rng(7)
        trace = [obs]
        for _ in range(20):
            obs, _, _, _, info = env.step(rng.uniform(-1, 1, size=6).astype(np.float32))
            trace.append(obs)
        runs.append((np.array(trace), info["reward_barrier"]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]


def test_seeded_determinism():
    def run():
        env = bfc.make_env(SPECS / "walkers/hopper-exp.yaml")
        env.reset(seed=11)
        env.action_space.seed(11)
        return [env.step(env.action_space.sample())[1] for _ in range(15)]

    assert run() == run()


def test_finite_difference_memory_is_reset_at_episode_start(tmp_path):
    spec = tmp_path / "fd.yaml"
    spec.write_text(
        "env: CartPole-v1\nbarriers:\n  - {name: pole, type: quadratic, indices: [2], bounds: [[-0.2095, 0.2095]],"
        " delta: {a: 1.0}, hdot: finite_difference}\n"
    )
    compiled = compile_spec(spec)
    env = bfc.make_env(compiled)
    obs0, _ = env.reset(seed=0)
    obs1, _, _, _, info = env.step(0)
    theta0, theta1 = float(obs0[2]), float(obs1[2])
    phi2 = 0.2095**2
    expected = -2 * theta1 * (theta1 - theta0) / 0.02 + (phi2 - theta1**2)
    assert info["reward_barrier"] == pytest.approx(expected, rel=1e-5)
    obs2, _ = env.reset(seed=1)
    _, _, _, _, info = env.step(1)
    assert env.unwrapped is not None
    # After the reset the difference is taken from the new episode's first observation, not the old one.
    obs3 = env.unwrapped.state
    expected = -2 * obs3[2] * (obs3[2] - obs2[2]) / 0.02 + (phi2 - obs3[2] ** 2)
    assert info["reward_barrier"] == pytest.approx(expected, rel=1e-4)


def test_wrapper_rejects_indices_past_the_observation():
    env = gym.make("CartPole-v1")
    term = BarrierTerm(
        name="x",
        kernel_name="quadratic",
        params={"a": 1.0},
        entry_names=("x",),
        obs_indices=(5,),
        lower=(0.0,),
        upper=(1.0,),
        hdot="none",
    )
    with pytest.raises(ValueError, match="observation index 5"):
        BarrierReward(env, Barrier(terms=(term,), dt=0.02))


def _term(kernel, hdot, params):
    return BarrierTerm(
        name=f"{kernel}_{hdot}",
        kernel_name=kernel,
        params=params,
        entry_names=("p", "q", "r"),
        obs_indices=(0, 3, 4),
        velocity_indices=(5, 6, 7) if hdot == "analytic" else None,
        lower=(-1.0, -0.5, 0.0),
        upper=(1.0, 0.7, 2.0),
        hdot=hdot,
        gamma=0.7,
        weight=1.3,
    )


@settings(max_examples=100, deadline=None)
@given(
    arrays(np.float64, 8, elements=st.floats(-3, 3)),
    arrays(np.float64, 8, elements=st.floats(-3, 3)),
    st.booleans(),
)
def test_single_observation_fast_path_equals_the_batched_barrier(obs, prev, scale_by_dt):
    terms = (
        _term("quadratic", "analytic", {"a": 0.5, "max_excess": 10.0}),
        _term("exponential", "finite_difference", {"a": 0.1, "b": 8.0, "max_exponent": 30.0}),
        _term("exponential", "analytic", {"a": 0.2, "b": 3.0}),
        _term("quadratic", "none", {"a": 1.0}),
    )
    barrier = Barrier(terms=terms, dt=0.05, scale_by_dt=scale_by_dt)
    fast = SingleObservationBarrier(barrier)
    total, per_term, hs = fast(obs, prev)
    out = barrier(obs[None], prev[None])
    assert total == pytest.approx(float(out.reward[0]), rel=1e-12, abs=1e-12)
    for value, name in zip(per_term, barrier.names, strict=True):
        assert value == pytest.approx(float(out.terms[name][0]), rel=1e-12, abs=1e-12)
    for value, name in zip(hs, barrier.names, strict=True):
        assert value == pytest.approx(float(out.h[name][0]), rel=1e-12, abs=1e-12)
