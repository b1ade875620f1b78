"""The shared batched MuJoCo base: its backends against plain ``mj_step``, divergence handling, a toy task on it."""

from __future__ import annotations

import logging

import mujoco
import numpy as np
import pytest
import torch

import bfc.envs  # noqa: F401 - registers the walkers
from bfc.envs.batched import BatchedEnv
from bfc.envs.mujoco_batched.backend import StateBackend, check_backend_name, nonfinite_rows
from bfc.envs.mujoco_batched.batch_cpu import BatchBackend
from bfc.envs.mujoco_batched.data_threads import ThreadedDataBackend
from bfc.envs.mujoco_batched.env import MujocoBatchedEnv, TaskStep
from bfc.envs.mujoco_batched.randomization import check_ranges
from bfc.envs.mujoco_batched.rollout_cpu import RolloutBackend
from bfc.envs.registry import make_batched_env
from bfc.errors import BfcSpecError
from bfc.spec.models import EnvSpec

PENDULUM = """
<mujoco>
  <option timestep="0.01"/>
  <worldbody>
    <geom type="plane" size="2 2 .1"/>
    <body pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0" range="-2 2" limited="true"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.05"/>
    </body>
  </worldbody>
  <actuator><motor joint="hinge" ctrlrange="-1 1" gear="2"/></actuator>
</mujoco>
"""


def _model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(PENDULUM)


def _loop_reference(model: mujoco.MjModel, qpos: np.ndarray, ctrls: np.ndarray, substeps: int, post: bool = False):
    """One MjData per env stepped by plain mj_step: the reference every CPU backend must equal."""
    out = []
    for i in range(qpos.shape[0]):
        data = mujoco.MjData(model)
        data.qpos[:] = qpos[i]
        mujoco.mj_forward(model, data)
        for ctrl in ctrls:
            data.ctrl[:] = ctrl[i]
            mujoco.mj_step(model, data, nstep=substeps)
            if post:
                mujoco.mj_rnePostConstraint(model, data)
        out.append((data.qpos.copy(), data.qvel.copy(), data.cfrc_ext.copy()))
    return out


@pytest.mark.parametrize("kind", ["batch", "threads"])
def test_cpu_backends_equal_plain_mj_step_bit_for_bit(kind: str) -> None:
    import gymnasium as gym

    model = gym.make("Hopper-v5").unwrapped.model  # RK4, contacts: the warm start matters to mj_step
    n, substeps = 3, 4
    rng = np.random.default_rng(0)
    qpos = model.qpos0 + rng.uniform(-0.05, 0.05, (n, model.nq))
    ctrls = rng.uniform(-1.0, 1.0, (30, n, model.nu))
    if kind == "batch":
        backend = BatchBackend(model, n, nthread=2)
    else:
        backend = ThreadedDataBackend(model, n, fields=("cfrc_ext",), nthread=2)
    assert isinstance(backend, StateBackend)
    backend.reset(torch.arange(n), torch.from_numpy(qpos), torch.zeros(n, model.nv, dtype=torch.float64))
    for ctrl in ctrls:
        assert not backend.step(torch.from_numpy(ctrl), substeps).any()
    for i, (q, v, cfrc) in enumerate(_loop_reference(model, qpos, ctrls, substeps, post=kind == "threads")):
        np.testing.assert_array_equal(backend.qpos[i].numpy(), q)
        np.testing.assert_array_equal(backend.qvel[i].numpy(), v)
        if kind == "threads":
            np.testing.assert_array_equal(backend.fields["cfrc_ext"][i].numpy(), cfrc)
            assert np.abs(cfrc).max() > 0.0  # the feet touched: contact forces were compared
    backend.close()


def test_rollout_backend_states_and_sensors() -> None:
    model = _model()
    backend = RolloutBackend(model, num_envs=2)
    backend.reset(torch.arange(2), torch.tensor([[0.5], [-0.5]], dtype=torch.float64), torch.zeros(2, 1))
    state, _ = backend.rollout(np.zeros((2, 5, 1)), nstep=5)
    assert state.shape == (2, 5, 1 + 1 + 1)
    assert backend.qpos[0, 0] < 0.5 and backend.qpos[1, 0] > -0.5  # both swing down
    backend.close()


def test_nonfinite_rows_and_backend_names() -> None:
    a = torch.tensor([[0.0, 1.0], [np.nan, 0.0], [0.0, np.inf]])
    assert nonfinite_rows(a).tolist() == [False, True, True]
    assert check_backend_name("warp", "x") == "warp"
    with pytest.raises(BfcSpecError, match="unknown physics backend"):
        check_backend_name("physx", "x")


def test_check_ranges_rejects_unknown_fields_and_bad_ranges() -> None:
    model = _model()
    assert check_ranges(model, {"body_mass": [0.9, 1.1]}, "f") == {"body_mass": (0.9, 1.1)}
    with pytest.raises(BfcSpecError, match="did you mean body_mass"):
        check_ranges(model, {"body_mas": [0.9, 1.1]}, "f")
    with pytest.raises(BfcSpecError, match="low <= high"):
        check_ranges(model, {"body_mass": [1.1, 0.9]}, "f")


@pytest.mark.parametrize("gym_id", ["HalfCheetah-v5", "Ant-v5"])
def test_nan_in_the_physics_ends_that_episode_only_and_is_logged(gym_id: str, caplog: pytest.LogCaptureFixture) -> None:
    """MuJoCo resets a NaN simulation to qpos0 on its own; the env ends that episode, the others step on."""
    env = make_batched_env(EnvSpec(id=f"bfc/{gym_id}"), num_envs=3)
    env.reset(seed=0)
    zeros = torch.zeros(3, env.num_actions)
    before = env.step(zeros).obs
    qvel = env.physics.qvel[1:2].clone()
    qvel[0, 2] = float("nan")
    env.physics.set_qvel(torch.tensor([1]), qvel)
    with caplog.at_level(logging.WARNING, logger="bfc.envs.mujoco_batched.env"):
        out = env.step(zeros)
    assert out.terminated.tolist() == [False, True, False] and not out.truncated.any()
    assert out.log["physics/diverged"].tolist() == [0.0, 1.0, 0.0]
    assert float(out.reward[1]) == 0.0 and all(float(v[1]) == 0.0 for k, v in out.log.items() if "reward" in k)
    torch.testing.assert_close(out.final_obs[1], before[1])  # its last finite observation
    assert torch.isfinite(out.obs).all() and torch.isfinite(out.final_obs).all()
    assert env.episode_length_buf.tolist() == [2, 0, 2]
    assert env.diverged_episodes == 1
    assert "physics diverged" in caplog.text and "[1]" in caplog.text
    out = env.step(zeros)
    assert not out.terminated.any() and out.log["physics/diverged"].sum() == 0.0
    env.close()


class _PendulumEnv(MujocoBatchedEnv):
    """A task on the base in a few lines: swing-up reward, termination past the joint range, reset noise."""

    num_obs, num_actions, env_id = 2, 1, "test/Pendulum"

    def __init__(self, num_envs: int) -> None:
        super().__init__(num_envs, "cpu", BatchBackend(_model(), num_envs), frame_skip=2, max_episode_length=50)
        self._reset_envs(self._all)

    def _reset_task(self, ids: torch.Tensor) -> None:
        n = int(ids.numel())
        qpos = 0.1 * (2.0 * torch.rand(n, 1, generator=self.generator, dtype=torch.float64) - 1.0)
        self.physics.reset(ids, qpos, torch.zeros(n, 1, dtype=torch.float64))

    def _observe(self, ids: torch.Tensor | None = None) -> torch.Tensor:
        obs = torch.cat([self.physics.qpos, self.physics.qvel], dim=1).float()
        return obs if ids is None else obs[ids]

    def _physics_step(self, actions: torch.Tensor) -> torch.Tensor:
        return self.physics.step(actions.double(), self.frame_skip)

    def _evaluate(self, actions: torch.Tensor, phys: torch.Tensor) -> TaskStep:
        angle = self.physics.qpos[:, 0]
        return TaskStep(reward=torch.cos(angle).float(), terminated=angle.abs() > 1.5)


def test_any_mjcf_plus_a_task_is_a_batched_env() -> None:
    env = _PendulumEnv(num_envs=4)
    assert isinstance(env, BatchedEnv) and env.dt == pytest.approx(0.02)
    obs = env.reset(seed=1)
    assert obs.shape == (4, 2)
    finished = torch.zeros(4, dtype=torch.bool)
    for _ in range(60):
        out = env.step(torch.ones(4, 1))  # full torque one way: it swings past 1.5 rad
        finished |= out.terminated | out.truncated
    assert finished.all() and (env.episode_length_buf < 60).all()
