"""The spec is resolved against the env that is shaped: kwargs of make_env / make_vector_env, and bfc.wrap(env)."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import bfc
from bfc.compiler import compile_spec
from bfc.errors import BfcError, BfcSpecError

from ..conftest import SPECS

HOPPER = SPECS / "walkers/hopper-exp.yaml"
WIDE = {"exclude_current_positions_from_observation": False}


def _thigh_index(env):
    term = env.barrier.terms[0]
    return term.obs_indices[term.entry_names.index("thigh_joint")]


def test_make_env_resolves_against_the_kwargs_it_builds_with():
    narrow, wide = bfc.make_env(HOPPER), bfc.make_env(HOPPER, **WIDE)
    assert narrow.observation_space.shape == (11,) and wide.observation_space.shape == (12,)
    # rootx enters the observation at index 0, so every joint moves up by one
    assert _thigh_index(wide) == _thigh_index(narrow) + 1
    obs, _ = wide.reset(seed=0)
    q = wide.unwrapped.data.qpos
    term = wide.barrier.terms[0]
    np.testing.assert_allclose(obs[list(term.obs_indices)], q[[3, 4, 5]], atol=1e-12)


def test_make_vector_env_resolves_against_its_kwargs():
    envs = bfc.make_vector_env(HOPPER, num_envs=2, **WIDE)
    assert envs.barrier.terms[0].obs_indices == bfc.make_env(HOPPER, **WIDE).barrier.terms[0].obs_indices
    envs.close()


def test_a_compiled_spec_with_kwargs_is_resolved_again():
    compiled = compile_spec(HOPPER)
    assert _thigh_index(bfc.make_env(compiled, **WIDE)) == _thigh_index(bfc.make_env(compiled)) + 1


def test_wrap_shapes_an_env_the_user_built():
    mine = gym.make("Hopper-v5", **WIDE)
    shaped = bfc.wrap(mine, HOPPER)
    assert _thigh_index(shaped) == _thigh_index(bfc.make_env(HOPPER, **WIDE))
    shaped.reset(seed=0)
    _, _, _, _, info = shaped.step(shaped.action_space.sample())
    assert "reward_barrier" in info and "reward_barrier_hdot" in info


def test_wrap_shapes_a_sync_vector_env_and_refuses_an_async_one():
    envs = gym.make_vec("Hopper-v5", num_envs=2, vectorization_mode="sync", **WIDE)
    shaped = bfc.wrap(envs, HOPPER)
    shaped.reset(seed=0)
    _, _, _, _, info = shaped.step(shaped.action_space.sample())
    assert info["reward_barrier"].shape == (2,)
    shaped.close()
    async_envs = gym.make_vec("CartPole-v1", num_envs=2, vectorization_mode="async")
    try:
        with pytest.raises(BfcError, match="cannot read the sub-envs"):
            bfc.wrap(async_envs, SPECS / "cartpole/quadratic.yaml")
    finally:
        async_envs.close()


def test_wrap_refuses_a_spec_that_does_not_fit_the_env():
    with pytest.raises(BfcSpecError, match="out of range"):
        bfc.wrap(gym.make("Pendulum-v1"), SPECS / "cartpole/quadratic.yaml")  # 3 entries; the spec reads index 3


def test_the_width_check_names_the_mismatch():
    from bfc.inject.factory import check_width

    compiled = compile_spec(HOPPER)
    with pytest.raises(BfcSpecError, match="12 observation entries but the spec was resolved against 11") as err:
        check_width(12, compiled, "env 'Hopper-v5'")
    assert err.value.field == "env.kwargs"


def test_env_kwargs_naming_files_resolve_relative_to_the_spec(tmp_path, monkeypatch):
    import shutil

    import yaml

    assets = Path(gym.__file__).parent / "envs" / "mujoco" / "assets"
    folder = tmp_path / "specs"
    folder.mkdir()
    shutil.copy(assets / "hopper.xml", folder / "my_hopper.xml")
    raw = yaml.safe_load(HOPPER.read_text())
    raw["env"] = {"id": "Hopper-v5", "kwargs": {"xml_file": "my_hopper.xml"}}
    spec = folder / "spec.yaml"
    spec.write_text(yaml.safe_dump(raw))
    monkeypatch.chdir(tmp_path)  # not the spec's folder
    compiled = compile_spec(spec)
    assert compiled.resolved.env.kwargs["xml_file"] == str((folder / "my_hopper.xml").resolve())
    assert bfc.make_env(compiled).observation_space.shape == (11,)
