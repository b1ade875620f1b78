import numpy as np
import pytest
import yaml
from gymnasium.vector import AutoresetMode

import bfc
from bfc.compiler import compile_spec
from bfc.inject.single import SingleObservationBarrier

from ..conftest import SPECS


def test_vector_barrier_equals_single_env_barrier(tmp_path):
    # The analytic rate reads one observation, so each env's barrier can be recomputed from it alone.
    data = yaml.safe_load((SPECS / "walkers/halfcheetah-exp.yaml").read_text())
    data["barriers"][0]["hdot"] = "analytic"
    (tmp_path / "cheetah-analytic.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    spec = compile_spec(tmp_path / "cheetah-analytic.yaml")
    envs = bfc.make_vector_env(spec, num_envs=3)
    obs, _ = envs.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs, reward, _, _, info = envs.step(rng.uniform(-1, 1, size=(3, 6)).astype(np.float32))
        for i in range(3):
            total, _, _ = SingleObservationBarrier(spec.barrier)(obs[i])
            assert info["reward_barrier"][i] == pytest.approx(total, rel=1e-9)
        np.testing.assert_allclose(reward, info["reward_vanilla"] + info["reward_barrier"])
        assert info["_reward_barrier"].all()


def _fd_spec(tmp_path):
    path = tmp_path / "fd.yaml"
    path.write_text(
        "env: CartPole-v1\nbarriers:\n  - {name: pole, type: quadratic, indices: [2], bounds: [[-0.2095, 0.2095]],"
        " delta: {a: 1.0}, hdot: finite_difference}\n"
    )
    return compile_spec(path)


def _expected(theta, prev_theta):
    return -2 * theta * (theta - prev_theta) / 0.02 + (0.2095**2 - theta**2)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_finite_difference_across_autoreset(tmp_path, mode):
    spec = _fd_spec(tmp_path)
    envs = bfc.make_vector_env(spec, num_envs=2, vector_kwargs={"autoreset_mode": mode})
    obs, _ = envs.reset(seed=0)
    prev = obs.copy()
    saw_reset = False
    for _ in range(200):
        actions = np.array([1, 0])  # env 0 always pushes right: it falls within a few dozen steps
        obs, reward, terminated, truncated, info = envs.step(actions)
        done = terminated | truncated
        for i in range(2):
            if mode == AutoresetMode.SAME_STEP and done[i]:
                reached = info["final_obs"][i]
                assert info["reward_barrier"][i] == pytest.approx(_expected(reached[2], prev[i, 2]), rel=1e-5)
                saw_reset = True
            elif mode == AutoresetMode.NEXT_STEP and reward[i] == 0.0 and info["reward_vanilla"][i] == 0.0:
                # The reset step: not shaped, and the memory restarts from the reset observation.
                assert info["reward_barrier"][i] == 0.0
                saw_reset = True
            else:
                assert info["reward_barrier"][i] == pytest.approx(_expected(obs[i, 2], prev[i, 2]), rel=1e-5)
        prev = obs.copy()
        if saw_reset and _ > 60:
            break
    assert saw_reset
