import copy

import mujoco
import numpy as np
import pytest
import torch

from bfc.envs.batched import BatchedEnv, BatchedStep
from bfc.envs.go1.env import OBS_NAMES, OBS_NAMES_BY_TASK, Go1AngleEnv, Go1JumpEnv, Go1VelocityEnv
from bfc.envs.go1.model import DEFAULT_POSE, JOINT_NAMES
from bfc.envs.go1.rotations import quat_from_roll_pitch_yaw, roll_pitch


@pytest.fixture
def env():
    env = Go1VelocityEnv(num_envs=2, domain_rand=False)
    yield env
    env.close()


def _place(env, roll: float = 0.0, pitch: float = 0.0, height: float = 0.35) -> None:
    n = env.num_envs
    qpos = torch.zeros(n, 19, dtype=torch.float64)
    qpos[:, 2] = height
    qpos[:, 3:7] = quat_from_roll_pitch_yaw(*(torch.full((n,), v, dtype=torch.float64) for v in (roll, pitch, 0.0)))
    qpos[:, 7:] = torch.from_numpy(DEFAULT_POSE)
    env.physics.reset(torch.arange(n), qpos, torch.zeros(n, 18, dtype=torch.float64))


def test_protocol_shapes_and_dtypes(env):
    assert isinstance(env, BatchedEnv)
    assert (env.num_envs, env.num_obs, env.num_actions, env.max_episode_length) == (2, 45, 12, 1000)
    assert env.dt == pytest.approx(0.02) and env.device == torch.device("cpu")
    assert len(OBS_NAMES) == 45 and OBS_NAMES[6:9] == ("cmd_vx", "cmd_vy", "cmd_yaw_rate")
    assert OBS_NAMES_BY_TASK["angle"][6:9] == ("cmd_roll", "cmd_pitch", "cmd_yaw_rate")
    obs = env.reset(seed=0)
    assert obs.shape == (2, 45) and obs.dtype == torch.float32
    out = env.step(torch.zeros(2, 12))
    assert isinstance(out, BatchedStep)
    assert out.obs.shape == out.final_obs.shape == (2, 45) and out.obs.dtype == torch.float32
    assert out.reward.shape == (2,) and out.reward.dtype == torch.float32
    assert out.terminated.dtype == out.truncated.dtype == torch.bool
    assert env.episode_length_buf.dtype == torch.long and env.episode_length_buf.tolist() == [1, 1]
    assert {"energy", "energy_abs", "reward/tracking_lin_vel", "reward/torques"} <= set(out.log)
    assert all(v.shape == (2,) for v in out.log.values())
    terms = sum(v for k, v in out.log.items() if k.startswith("reward/"))
    torch.testing.assert_close(terms, out.reward)


def test_zero_actions_stand_for_five_seconds(env):
    env.reset(seed=0)
    done = torch.zeros(2, dtype=torch.bool)
    for _ in range(250):
        out = env.step(torch.zeros(2, 12))
        done |= out.terminated | out.truncated
    assert not done.any()
    height = env.physics.qpos[:, 2]
    assert (height > 0.25).all() and (height < 0.31).all()
    roll, pitch = roll_pitch(env.physics.qpos[:, 3:7])
    assert roll.abs().max() < 0.1 and pitch.abs().max() < 0.1


def test_tilt_past_the_limit_terminates_and_auto_resets(env):
    env.reset(seed=0)
    _place(env, roll=1.2, height=1.0)  # in the air: no contact, only the tilt
    env.commands[:] = 0.0
    out = env.step(torch.zeros(2, 12))
    assert out.terminated.all() and not out.truncated.any()
    assert out.final_obs[:, 4].abs().min() > 0.9  # gravity_y of a trunk rolled by 1.2 rad
    assert out.obs[:, 5].tolist() == pytest.approx([-1.0, -1.0])  # reset to level
    assert env.episode_length_buf.tolist() == [0, 0]
    _place(env, pitch=0.9, height=1.0)
    assert not env.step(torch.zeros(2, 12)).terminated.any()


def test_trunk_on_the_floor_terminates(env):
    env.reset(seed=0)
    _place(env, height=0.05)
    assert env.step(torch.zeros(2, 12)).terminated.all()


def test_time_out_is_truncated_not_terminated():
    env = Go1VelocityEnv(num_envs=2, domain_rand=False, episode_length_s=0.1)
    assert env.max_episode_length == 5
    env.reset(seed=0)
    for t in range(5):
        out = env.step(torch.zeros(2, 12))
        assert out.truncated.all() == (t == 4) and not out.terminated.any()
    assert env.episode_length_buf.tolist() == [0, 0]
    torch.testing.assert_close(out.obs[:, 9:21], torch.zeros(2, 12))  # back at the default pose
    env.close()


def test_final_obs_equals_obs_where_not_done():
    env = Go1VelocityEnv(num_envs=2, domain_rand=True)
    env.reset(seed=1)
    env.episode_length_buf[0] = env.max_episode_length - 1
    out = env.step(torch.zeros(2, 12))
    assert out.truncated.tolist() == [True, False]
    torch.testing.assert_close(out.obs[1], out.final_obs[1])
    assert not torch.equal(out.obs[0], out.final_obs[0])
    env.close()


def test_energy_log_equals_the_work_of_the_joint_torques(env):
    env.reset(seed=0)
    for _ in range(10):
        env.step(0.5 * torch.ones(2, 12))
    # replay env 0's next step on its own model, one mj_step at a time, from the same state
    model = copy.copy(env.physics.models[0])
    data = mujoco.MjData(model)
    data.qpos[:] = env.physics.qpos[0].numpy()
    data.qvel[:] = env.physics.qvel[0].numpy()
    action = torch.linspace(-1.0, 1.0, 12).repeat(2, 1)
    data.ctrl[:] = (env.default_joint_pos + env.action_scale * action[0]).double().numpy()
    energy = energy_abs = 0.0
    for _ in range(4):
        q_before = data.qpos[7:].copy()
        mujoco.mj_step(model, data)
        for j in range(12):
            work = data.actuator_force[j] * (data.qpos[7 + j] - q_before[j])
            energy += work
            energy_abs += abs(work)
    out = env.step(action)
    assert out.log["energy"][0].item() == pytest.approx(energy, rel=1e-4, abs=1e-6)
    assert out.log["energy_abs"][0].item() == pytest.approx(energy_abs, rel=1e-4, abs=1e-6)
    assert out.log["energy_abs"][0] > 0


def test_joint_slots_map_joints_to_observation_entries(env):
    info = env.bfc_env_info()
    assert info.obs_dim == 45 and info.dt == pytest.approx(0.02) and info.obs_names == OBS_NAMES
    assert tuple(info.joints) == JOINT_NAMES and len(info.reset_obs) == 45
    description = {j.name: j for j in info.description.joints}
    env.reset(seed=0)
    for _ in range(20):
        out = env.step(torch.randn(2, 12, generator=torch.Generator().manual_seed(_)))
    q, qd = env.physics.qpos[:, 7:].float(), env.physics.qvel[:, 6:].float()
    for j, name in enumerate(JOINT_NAMES):
        slot = info.joints[name]
        assert slot.offset == pytest.approx(DEFAULT_POSE[j]) and (slot.scale, slot.vel_scale) == (1.0, 0.05)
        torch.testing.assert_close(out.obs[:, slot.obs_index], slot.scale * (q[:, j] - slot.offset))
        torch.testing.assert_close(out.obs[:, slot.obs_vel_index], slot.vel_scale * qd[:, j])
        joint = description[name]
        assert joint.nominal == pytest.approx(DEFAULT_POSE[j]) and joint.nominal_inside
        assert joint.obs_index == slot.obs_index


def test_domain_randomisation_ranges_and_off_switch():
    env = Go1VelocityEnv(num_envs=8, domain_rand=True)
    env.reset(seed=0)
    p = env.params
    assert ((p.friction >= 0.5) & (p.friction <= 1.25)).all() and p.friction.std() > 0
    assert ((p.added_mass >= -1.0) & (p.added_mass <= 2.0)).all()
    assert p.com_offset.abs().max() <= 0.02
    assert ((p.motor_strength >= 0.9) & (p.motor_strength <= 1.1)).all()
    assert ((p.kp >= 18.0) & (p.kp <= 22.0)).all() and ((p.kd >= 0.45) & (p.kd <= 0.55)).all()
    joints = env.physics.qpos[:, 7:] - torch.from_numpy(DEFAULT_POSE)
    assert joints.abs().max() <= 0.1 and joints.abs().max() > 0.0
    for i in range(8):  # what the models hold is what was drawn
        model = env.physics.model_params(i)
        assert np.allclose(model["friction"], p.friction[i].item())
        assert model["trunk_mass"] == pytest.approx(5.204 + p.added_mass[i].item(), abs=1e-6)
        np.testing.assert_allclose(model["actuator_gain"], (p.motor_strength[i] * p.kp[i]).numpy(), rtol=1e-6)
    # observation noise on, pushes on
    assert env.obs_noise and env.pushes
    env.episode_length_buf[:] = round(8.0 / env.dt) - 1
    env.step(torch.zeros(8, 12))
    assert env.physics.qvel[:, :2].abs().max() <= 0.5 + 0.05 and env.physics.qvel[:, :2].abs().max() > 0.05
    env.close()

    off = Go1VelocityEnv(num_envs=2, domain_rand=False)
    assert not off.obs_noise and not off.pushes
    p = off.params
    assert (p.friction == 0.8).all() and (p.added_mass == 0).all() and (p.com_offset == 0).all()
    assert (p.kp == 20.0).all() and (p.kd == 0.5).all() and (p.motor_strength == 1.0).all()
    obs = off.reset(seed=0)
    assert torch.equal(obs[:, 9:], torch.zeros(2, 36)) and obs[:, :6].tolist() == [[0, 0, 0, 0, 0, -1]] * 2
    assert Go1VelocityEnv(num_envs=1, eval_mode=True).domain_rand is False
    off.close()


def test_seeding_repeats_and_differs():
    def rollout(seed: int) -> torch.Tensor:
        env = Go1VelocityEnv(num_envs=2, domain_rand=True)
        obs = [env.reset(seed=seed)]
        obs += [env.step(torch.full((2, 12), 0.3)).obs for _ in range(3)]
        env.close()
        return torch.stack(obs)

    assert torch.equal(rollout(3), rollout(3))
    assert not torch.equal(rollout(3), rollout(4))


def test_the_physics_thread_count_changes_nothing_but_speed():
    # benchmarks/go1_jobs_threads.py times runs at nthread 1 against the default: that is a fair comparison only
    # if every env steps the same either way (each has its own MjData, whichever thread steps it).
    def rollout(nthread: int) -> torch.Tensor:
        env = Go1VelocityEnv(num_envs=5, domain_rand=True, nthread=nthread)
        assert env.physics.nthread == nthread
        actions = torch.randn(20, 5, 12, generator=torch.Generator().manual_seed(0))
        obs = [env.reset(seed=1)] + [env.step(a).obs for a in actions]
        env.close()
        return torch.stack(obs)

    assert torch.equal(rollout(1), rollout(3))


@pytest.mark.parametrize(("cls", "slot"), [(Go1AngleEnv, (-0.3, 0.3)), (Go1JumpEnv, (0.27, 0.45))])
def test_angle_and_jump_envs_step_with_their_commands(cls, slot):
    env = cls(num_envs=4, domain_rand=False)
    obs = env.reset(seed=0)
    low, high = slot
    assert ((obs[:, 6] >= low) & (obs[:, 6] <= high)).all()
    torch.testing.assert_close(obs[:, 6:9], env.commands)
    out = env.step(torch.zeros(4, 12))
    assert out.reward.shape == (4,) and torch.isfinite(out.reward).all()
    env.close()
