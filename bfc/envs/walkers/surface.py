"""What bfc reads of a Gymnasium MuJoCo env, over one ``MjData`` of a batched walker's model.

:func:`bfc.robot.describe_env` learns a Gymnasium env's joint layout by probing: it reads ``model``, ``data``,
``init_qpos`` and ``fullpath`` from ``env.unwrapped``, calls ``set_state(qpos, qvel)`` with a state whose
entries are all distinct and finds each joint's value in ``_get_obs()``. :class:`MujocoSurface` offers exactly
that, with the batched walker's own observation code (:meth:`~bfc.envs.walkers.task.WalkerTask.observe`) on a
single ``MjData``, so the batched env's layout is found the same way as the Gymnasium id's, not typed in.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch
from gymnasium.utils import seeding

from bfc.envs.walkers.task import WalkerTask

__all__ = ["MujocoSurface"]


class MujocoSurface:
    """A Gymnasium ``MujocoEnv``'s probing surface for one walker (see the module docstring).

    Args:
        task: The walker's task (its observation code).
        model: The walker's compiled model.
        fullpath: The MJCF file it came from (bfc reads its angle unit).
    """

    spec = None
    """No Gymnasium spec (``describe_env`` is given the source name)."""

    def __init__(self, task: WalkerTask, model: mujoco.MjModel, fullpath: str) -> None:
        self.task = task
        self.model = model
        self.data = mujoco.MjData(model)
        self.fullpath = fullpath
        self.init_qpos = task.init_qpos.copy()
        self.init_qvel = task.init_qvel.copy()
        mujoco.mj_forward(model, self.data)

    @property
    def unwrapped(self) -> MujocoSurface:
        """Itself, as for an unwrapped Gymnasium env."""
        return self

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Gymnasium's ``set_state``: write ``qpos`` ``[nq]`` and ``qvel`` ``[nv]``, then ``mj_forward``."""
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)

    def _get_obs(self, at_reset: bool = False) -> np.ndarray:
        """The walker's observation of the current ``data``. Shape: ``[num_obs]``, float64."""
        d = self.data
        fields = {name: torch.from_numpy(np.array(getattr(d, name)))[None] for name in self.task.fields}
        obs = self.task.observe(
            torch.from_numpy(d.qpos.copy())[None],
            torch.from_numpy(d.qvel.copy())[None],
            fields,
            torch.tensor([at_reset]),
        )
        return obs[0].numpy()

    def reset_obs(self, seed: int) -> np.ndarray:
        """The observation of Gymnasium's ``reset(seed=seed)``: its reset noise, drawn as Gymnasium draws it.

        Returns:
            Shape: ``[num_obs]``, float64.
        """
        mujoco.mj_resetData(self.model, self.data)
        qpos, qvel = self.task.reset_state(1, seeding.np_random(seed)[0])
        self.set_state(qpos[0], qvel[0])
        return self._get_obs(at_reset=True)
