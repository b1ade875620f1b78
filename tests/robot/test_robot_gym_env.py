from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from bfc.errors import BfcError
from bfc.robot import RobotDescription, describe_env, load_gym_env_model


def check_indices_by_setting_state(env_id: str, desc: RobotDescription) -> None:
    """Independent check: put random values in qpos/qvel and read them back at the derived indices."""
    env = gym.make(env_id)
    try:
        env.reset(seed=1)
        model = env.unwrapped.model
        rng = np.random.default_rng(123)
        qpos = rng.uniform(-1.0, 1.0, model.nq)
        qvel = rng.uniform(-9.0, 9.0, model.nv)
        env.unwrapped.set_state(qpos, qvel)
        obs = env.unwrapped._get_obs()
    finally:
        env.close()
    for j in desc.joints:
        if j.obs_index is not None:
            assert obs[j.obs_index] == qpos[j.qpos_address], j.name
        if j.obs_vel_index is not None:
            assert obs[j.obs_vel_index] == qvel[j.qvel_address], j.name


def test_half_cheetah_drops_root_x() -> None:
    desc = load_gym_env_model("HalfCheetah-v5")
    assert desc.kind == "gym" and desc.source == "HalfCheetah-v5" and desc.nominal_source == "env init_qpos"
    names = [j.name for j in desc.joints]
    assert names == ["rootx", "rootz", "rooty", "bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"]
    assert desc.joint("rootx").obs_index is None  # excluded from the observation
    for j in desc.limited_joints:
        assert j.obs_index == j.qpos_address - 1
        assert j.obs_vel_index == 8 + j.qvel_address  # 8 positions, then all 9 velocities
        assert j.nominal_inside is True
    bthigh = desc.joint("bthigh")
    assert (bthigh.lower, bthigh.upper, bthigh.raw_unit) == (-0.52, 1.05, "rad")  # half_cheetah.xml is in radians
    assert bthigh.effort == pytest.approx(120.0)  # ctrlrange 1 * gear 120
    assert [j.name for j in desc.select("b*")] == ["bthigh", "bshin", "bfoot"]
    check_indices_by_setting_state("HalfCheetah-v5", desc)


def test_ant_drops_root_xy_and_skips_free_joint() -> None:
    desc = load_gym_env_model("Ant-v5")
    names = [j.name for j in desc.joints]
    assert "root" not in names and len(names) == 8
    for j in desc.joints:
        assert j.obs_index == j.qpos_address - 2  # qpos[0:2] (x, y) are dropped
        assert j.obs_vel_index is not None
    ankles = desc.select("ankle_*")
    assert len(ankles) == 4
    assert all(j.nominal == 0.0 and j.nominal_inside is False for j in ankles)  # Ant's default pose is outside
    assert all(j.nominal_inside is True for j in desc.select("hip_*"))
    assert desc.joint("ankle_1").raw_unit == "deg" and desc.joint("ankle_1").raw_lower == pytest.approx(30.0)
    check_indices_by_setting_state("Ant-v5", desc)


def test_hopper_velocity_indices_and_nominal() -> None:
    desc = load_gym_env_model("Hopper-v5")
    assert desc.joint("rootz").nominal == 1.25
    thigh = desc.joint("thigh_joint")
    assert (thigh.obs_index, thigh.obs_vel_index) == (2, 8)
    assert thigh.nominal_inside is True  # 0 sits exactly on the upper limit
    check_indices_by_setting_state("Hopper-v5", desc)


def test_humanoid_drops_root_xy() -> None:
    desc = load_gym_env_model("Humanoid-v5")
    assert "root" not in [j.name for j in desc.joints]
    assert all(j.obs_index == j.qpos_address - 2 for j in desc.joints)
    check_indices_by_setting_state("Humanoid-v5", desc)


def test_describe_env_restores_state_and_rng() -> None:
    env, twin = gym.make("Hopper-v5"), gym.make("Hopper-v5")
    try:
        env.reset(seed=7)
        twin.reset(seed=7)
        action = np.full(env.action_space.shape, 0.3)
        env.step(action)
        twin.step(action)
        desc = describe_env(env)
        assert desc.source == "Hopper-v5"
        np.testing.assert_array_equal(env.unwrapped.data.qpos, twin.unwrapped.data.qpos)
        np.testing.assert_array_equal(env.unwrapped.data.qvel, twin.unwrapped.data.qvel)
        obs_a, *_ = env.step(action)
        obs_b, *_ = twin.step(action)
        np.testing.assert_allclose(obs_a, obs_b, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(env.reset()[0], twin.reset()[0])  # RNG untouched
    finally:
        env.close()
        twin.close()


def test_non_mujoco_env_is_an_error() -> None:
    with pytest.raises(BfcError, match="has no MuJoCo model; give explicit bounds and indices"):
        load_gym_env_model("CartPole-v1")


@pytest.mark.parametrize(("env_id", "suggestion"), [("HalfCheeta-v5", "HalfCheetah-v5"), ("Ant-v9", "Ant-v5")])
def test_unknown_env_suggests_close_matches(env_id: str, suggestion: str) -> None:
    with pytest.raises(BfcError, match="unknown Gymnasium env id") as err:
        load_gym_env_model(env_id)
    assert suggestion in str(err.value) and err.value.fix


def test_bad_env_kwargs_are_a_bfc_error() -> None:
    with pytest.raises(BfcError, match="cannot create"):
        load_gym_env_model("Hopper-v5", {"no_such_option": 1})
