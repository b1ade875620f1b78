"""The batched walkers as bfc envs: registration, protocol, kwargs, the resolver's view of them, bad input."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
import torch

import bfc.envs  # noqa: F401 - registers the walkers
from bfc.compiler.env_info import describe_gym_env, probe_env
from bfc.envs.batched import BatchedEnv
from bfc.envs.registry import batched_env_ids, make_batched_env
from bfc.envs.walkers.spec import gym_defaults
from bfc.errors import BfcSpecError
from bfc.spec.models import EnvSpec

WALKERS = ("HalfCheetah-v5", "Hopper-v5", "Walker2d-v5", "Ant-v5", "Humanoid-v5")
SHAPES = {  # Gymnasium v5: observation size, actions, dt
    "HalfCheetah-v5": (17, 6, 0.05),
    "Hopper-v5": (11, 3, 0.008),
    "Walker2d-v5": (17, 6, 0.008),
    "Ant-v5": (105, 8, 0.05),
    "Humanoid-v5": (348, 17, 0.015),
}
ASSETS = Path(gym.__file__).parent / "envs" / "mujoco" / "assets"


def _make(gym_id: str, num_envs: int = 2, **kwargs: object):
    return make_batched_env(EnvSpec(id=f"bfc/{gym_id}", kwargs=kwargs), num_envs=num_envs)


@pytest.mark.parametrize("gym_id", WALKERS)
def test_registered_with_gymnasiums_shapes(gym_id: str) -> None:
    assert f"bfc/{gym_id}" in batched_env_ids()
    env = _make(gym_id)
    assert isinstance(env, BatchedEnv)
    num_obs, num_actions, dt = SHAPES[gym_id]
    assert (env.num_obs, env.num_actions, env.max_episode_length) == (num_obs, num_actions, 1000)
    assert env.dt == pytest.approx(dt) and env.dt == gym.make(gym_id).unwrapped.dt
    obs = env.reset(seed=0)
    assert obs.shape == (2, num_obs) and obs.dtype == torch.float32
    out = env.step(torch.zeros(2, num_actions))
    assert out.obs.shape == out.final_obs.shape == (2, num_obs) and out.reward.dtype == torch.float32
    assert out.terminated.dtype == out.truncated.dtype == torch.bool
    terms = sum(v for k, v in out.log.items() if k.startswith("reward/"))
    torch.testing.assert_close(terms, out.reward)
    assert len(env.obs_names) == num_obs and len(set(env.obs_names)) == num_obs
    env.close()


@pytest.mark.parametrize("gym_id", WALKERS)
def test_env_info_resolves_as_the_gymnasium_id(gym_id: str) -> None:
    """Joint slots, nominal pose, limits, dt and reset observation: what the resolver reads equals Gymnasium's."""
    ours = probe_env(EnvSpec(id=f"bfc/{gym_id}"))
    reference = gym.make(gym_id)
    theirs = describe_gym_env(reference, gym_id)
    reference.close()
    assert ours.obs_dim == theirs.obs_dim and ours.dt == theirs.dt
    assert dict(ours.joints) == dict(theirs.joints) and ours.joints
    assert ours.reset_obs == theirs.reset_obs
    assert dataclasses.replace(ours.description, source=gym_id) == theirs.description


def test_compiled_barrier_indices_equal_the_gymnasium_ids(tmp_path: Path) -> None:
    from bfc.compiler.compile import compile_spec
    from bfc.spec.load import load_spec

    text = (
        "env: {id: ENV}\nrobot: env\nbarriers:\n  - name: joints\n    type: quadratic\n    joints: all\n"
        "    bounds: {from: robot, margin: -0.05}\n    delta: {a: 0.1}\n    gamma: 1.0\n    hdot: difference\n"
        "    nominal_check: warn\ntrainer: {algo: sb3.ppo, timesteps: 1000}\n"
    )
    resolved = {}
    for env_id in ("Ant-v5", "bfc/Ant-v5"):
        path = tmp_path / f"{env_id.replace('/', '_')}.yaml"
        path.write_text(text.replace("ENV", env_id), encoding="utf-8")
        (barrier,) = compile_spec(load_spec(path)).resolved.barriers
        resolved[env_id] = [
            (e.name, e.obs_index, e.velocity_index, e.lower, e.upper, e.nominal) for e in barrier.entries
        ]
    assert resolved["Ant-v5"] == resolved["bfc/Ant-v5"] and len(resolved["Ant-v5"]) == 8


def test_gymnasium_view_has_the_ids_spaces_and_probing_surface() -> None:
    from bfc.robot import describe_env

    env = gym.make("bfc/Humanoid-v5")
    reference = gym.make("Humanoid-v5")
    assert env.action_space == reference.action_space  # [-0.4, 0.4], float32
    assert env.observation_space.shape == reference.observation_space.shape
    assert env.observation_space.dtype == np.float64
    obs, _ = env.reset(seed=4)
    np.testing.assert_array_equal(obs, reference.reset(seed=4)[0])
    ours, theirs = describe_env(env, source="x"), describe_env(reference, source="x")
    assert ours == theirs
    env.close()
    reference.close()


def test_gymnasium_kwargs_reach_the_env() -> None:
    kwargs = {"ctrl_cost_weight": 0.5, "exclude_current_positions_from_observation": False}
    env = _make("Hopper-v5", num_envs=1, healthy_z_range=[0.7, 5.0], **kwargs)
    assert env.num_obs == 12 and env.task.params["healthy_z_range"] == (0.7, 5.0)
    reference = gym.make("Hopper-v5", healthy_z_range=(0.7, 5.0), **kwargs)
    obs, _ = reference.reset(seed=1)
    env.reset(seed=1)
    action = np.full(3, 0.5)
    gym_obs, gym_reward, *_ = reference.step(action)
    out = env.step(torch.from_numpy(action)[None])
    np.testing.assert_allclose(out.final_obs[0].numpy(), gym_obs, atol=1e-6)
    assert float(out.reward[0]) == pytest.approx(gym_reward, abs=1e-6)
    assert float(out.log["reward/ctrl"][0]) == pytest.approx(-0.5 * 0.75)


def test_ant_without_contact_forces_and_humanoid_without_cinert() -> None:
    assert _make("Ant-v5", include_cfrc_ext_in_observation=False).num_obs == 27
    assert _make("Humanoid-v5", include_cinert_in_observation=False).num_obs == 348 - 130


def test_clip_actions_clips_to_ctrlrange_before_the_control_cost() -> None:
    clipped, raw = _make("HalfCheetah-v5", clip_actions=True), _make("HalfCheetah-v5")
    big = torch.full((2, 6), 3.0)
    assert float(clipped.step(big).log["reward/ctrl"][0]) == pytest.approx(-0.1 * 6 * 1.0)
    assert float(raw.step(big).log["reward/ctrl"][0]) == pytest.approx(-0.1 * 6 * 9.0)  # Gymnasium's: unclipped


@pytest.mark.parametrize("gym_id", WALKERS)
def test_the_model_is_bit_identical_to_gymnasiums_without_the_deprecated_settotalmass(gym_id: str) -> None:
    # half_cheetah.xml sets settotalmass, which MuJoCo 4 deprecates: bfc applies it after compiling instead.
    # Every numeric field must equal Gymnasium's own compile (which still uses the attribute), or the physics
    # behind the committed results would change.
    xml = ASSETS / gym_defaults(gym_id.removesuffix("-v5"))["xml_file"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no deprecation warning from bfc's compile
        ours = _make(gym_id).model
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gyms = mujoco.MjModel.from_xml_path(str(xml))
    differ = [
        name
        for name in dir(gyms)
        if not name.startswith("_")
        and isinstance(expected := getattr(gyms, name), np.ndarray)
        and expected.dtype.kind in "fiu"
        and not np.array_equal(expected, getattr(ours, name), equal_nan=True)
    ]
    assert differ == []


def test_xml_file_with_the_same_layout_is_accepted(tmp_path: Path) -> None:
    spec = mujoco.MjSpec.from_file(str(ASSETS / "half_cheetah.xml"))
    spec.actuators[0].gear[0] = 200.0  # same joints, bodies and actuators
    stronger = tmp_path / "stronger_cheetah.xml"
    with warnings.catch_warnings():
        # to_xml compiles the spec, deprecated settotalmass and all (MuJoCo warns), and writes the scaled masses
        warnings.simplefilter("ignore")
        stronger.write_text(spec.to_xml(), encoding="utf-8")
    env = _make("HalfCheetah-v5", xml_file=str(stronger))
    assert env.num_obs == 17 and env.model.actuator_gear[0, 0] == 200.0
    assert env.model.body_mass.sum() == pytest.approx(14.0)  # the masses of Gymnasium's compile


def test_xml_file_with_another_layout_is_an_error_naming_the_kwarg() -> None:
    with pytest.raises(BfcSpecError, match="xml_file") as info:
        _make("HalfCheetah-v5", xml_file=str(ASSETS / "hopper.xml"))
    assert info.value.field == "env.kwargs" and "layout" in info.value.message


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"render_mode": "rgb_array"}, "render_mode"),
        ({"default_camera_config": {"distance": 4.0}}, "default_camera_config"),
        ({"ctrl_cost": 0.1}, "ctrl_cost"),
        ({"xml_file": "no_such_cheetah.xml"}, "xml_file"),
        ({"frame_skip": 0}, "frame_skip"),
        ({"dtype": "float16"}, "dtype"),
        ({"domain_rand": {"body_mas": [0.9, 1.1]}}, "body_mas"),
    ],
)
def test_unsupported_or_bad_kwargs_are_errors_naming_them(kwargs: dict, named: str) -> None:
    with pytest.raises(BfcSpecError, match=named) as info:
        _make("HalfCheetah-v5", **kwargs)
    assert info.value.field is not None and info.value.field.startswith("env.kwargs")


def test_typo_kwarg_suggests_the_gymnasium_one() -> None:
    with pytest.raises(BfcSpecError) as info:
        _make("Hopper-v5", healthy_z_rang=[0.7, 2.0])
    assert "healthy_z_range" in (info.value.fix or "")


def test_unknown_walker_id_lists_the_walkers() -> None:
    with pytest.raises(BfcSpecError) as info:
        make_batched_env(EnvSpec(id="bfc/Walker-v5"), num_envs=1)
    assert info.value.field == "env.id"
    assert all(f"bfc/{w}" in info.value.message for w in WALKERS)
    assert "bfc/Walker2d-v5" in (info.value.fix or "")
    from bfc.envs.walkers.spec import walker_spec

    with pytest.raises(BfcSpecError, match="bfc/HalfCheetah-v5, bfc/Hopper-v5"):
        walker_spec("Cheetah")


def test_unknown_backend_is_an_error() -> None:
    with pytest.raises(BfcSpecError, match="unknown physics backend") as info:
        _make("Hopper-v5", backend="bullet")
    assert info.value.field == "env.backend"


def test_domain_rand_scales_model_fields_per_env_and_eval_mode_turns_it_off() -> None:
    for gym_id, read in (
        ("Hopper-v5", lambda env: env.physics._batch.expanded("body_mass")),
        ("Ant-v5", lambda env: np.stack([m.body_mass for m in env.physics.models])),
    ):
        env = _make(gym_id, num_envs=3, domain_rand={"body_mass": [0.5, 1.5]})
        env.reset(seed=0)
        masses = read(env)
        ratio = masses[:, 1:] / env.model.body_mass[1:]
        assert np.ptp(ratio[:, 0]) > 0.01  # differs between envs
        np.testing.assert_allclose(ratio, ratio[:, :1] * np.ones_like(ratio))  # one scale per env and field
        assert ((ratio > 0.5) & (ratio < 1.5)).all()
        assert (
            make_batched_env(
                EnvSpec(id=f"bfc/{gym_id}", kwargs={"domain_rand": {"body_mass": [0.5, 1.5]}}),
                num_envs=1,
                eval_mode=True,
            ).randomizer
            is None
        )


def test_spec_files_compile_with_the_walkers(repo: Path) -> None:
    from bfc.compiler.compile import compile_spec
    from bfc.spec.load import load_spec

    specs = sorted((repo / "specs" / "walkers").glob("ppo*/*.yaml"))  # ppo/ (1M, the zoo's) and ppo-10m/
    assert any(p.parent.name == "ppo-10m" for p in specs)
    for path in specs:
        compiled = compile_spec(load_spec(path))
        assert compiled.resolved.env.id.startswith("bfc/") and compiled.resolved.barriers
        assert compiled.resolved.barriers[0].hdot == "difference"
