"""A CPU backend for envs that read ``mj_rnePostConstraint`` after ``mj_step``: one ``MjData`` per env, in threads.

Gymnasium's Ant and Humanoid observe ``cfrc_ext`` (contact forces per body) as ``mj_rnePostConstraint`` computes
it right after ``mj_step``: from the contacts and constraint forces of the step's *last* forward evaluation,
which with their RK4 integrator is RK4's fourth stage. Neither ``mujoco.batch`` nor ``mujoco.rollout`` can run
``mj_rnePostConstraint`` between steps, and a sensor that makes MuJoCo compute it inside the step sees RK4's
first stage only (RK4 skips sensors in the later stages), which differs by up to the whole contact force on
the step a contact starts. So this backend keeps one ``MjData`` per env and does what Gymnasium does, per env:
``ctrl = a``, ``mj_step(nstep)``, ``mj_rnePostConstraint``.

The per-env loop is the price of that exactness: it runs in ``nthread`` threads (the calling one included;
MuJoCo's functions release the GIL), each over a fixed chunk of envs, and each iteration is one C call of a
frame-skip's worth of physics (0.2 to 0.5 ms for Ant and Humanoid) plus a few row copies into the batched
arrays, about 2 % of it (``benchmarks/walkers.py`` measures the env against raw physics).

State and the derived fields asked for live in batched NumPy arrays refreshed after every call (``qpos``,
``qvel`` and :attr:`ThreadedDataBackend.fields` are torch views of them); writes go through :meth:`reset` and
:meth:`set_qvel`. Divergence is reported as by :class:`~bfc.envs.mujoco_batched.batch_cpu.BatchBackend`
(MuJoCo's bad-state warnings rose during the step).
"""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
import torch

from bfc.envs.mujoco_batched.batch_cpu import DIVERGENCE_WARNINGS

__all__ = ["ThreadedDataBackend"]


class ThreadedDataBackend:
    """``N`` envs of ``model`` on the CPU, each ``mj_step`` then ``mj_rnePostConstraint`` (see the module docstring).

    Args:
        model: The compiled model (shared by every env: it is only read).
        num_envs: Number of envs ``N``.
        fields: Derived ``MjData`` fields to gather after every call (``"cfrc_ext"``, ``"cinert"``, ...).
        nthread: Threads, the calling one included; default ``min(os.cpu_count(), N)``.
        post_constraint: Run ``mj_rnePostConstraint`` after each step (fills ``cfrc_ext``, ``cacc``, ``cfrc_int``).
        per_env_models: Give every env its own copy of ``model`` (for :meth:`set_model_field`).

    Example:
        >>> model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body><freejoint/><geom size=".1"/>'
        ...                                        '</body></worldbody></mujoco>')
        >>> backend = ThreadedDataBackend(model, num_envs=2, fields=("cfrc_ext",))
        >>> backend.step(torch.zeros(2, 0, dtype=torch.float64), substeps=5).tolist()
        [False, False]
        >>> tuple(backend.fields["cfrc_ext"].shape)
        (2, 2, 6)
        >>> backend.close()
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        num_envs: int,
        fields: Sequence[str] = (),
        nthread: int | None = None,
        post_constraint: bool = True,
        per_env_models: bool = False,
    ) -> None:
        self.model = model
        self.num_envs = num_envs
        self.nq, self.nv, self.nu = int(model.nq), int(model.nv), int(model.nu)
        self.physics_dt = float(model.opt.timestep)
        self.post_constraint = post_constraint
        self.models = [copy.copy(model) for _ in range(num_envs)] if per_env_models else [model] * num_envs
        """The model of each env (copies with ``per_env_models``, else ``model`` itself ``N`` times)."""
        self.datas = [mujoco.MjData(model) for _ in range(num_envs)]
        """One ``MjData`` per env (read them for anything not gathered; write only through the methods)."""
        for data in self.datas:
            mujoco.mj_forward(model, data)
        # Live views of each env's warning counters: reading three of them costs under 1 us per env.
        self._warnings = [data.warning.number for data in self.datas]
        self._names = ("qpos", "qvel", *fields)
        self._arrays = {name: np.zeros((num_envs, *getattr(self.datas[0], name).shape)) for name in self._names}
        self._views = {name: torch.from_numpy(array) for name, array in self._arrays.items()}
        # Per env, (row of the batched array, live view of the MjData field): the gather is a copy per pair.
        self._pairs = [
            [(self._arrays[name][i], getattr(data, name)) for name in self._names] for i, data in enumerate(self.datas)
        ]
        self.fields = {name: self._views[name] for name in fields}
        """Gathered derived fields, torch views ``[N, ...]`` refreshed by every call (read only)."""
        self._ctrl = np.zeros((num_envs, self.nu))
        self._diverged = np.zeros(num_envs, dtype=bool)
        self._gather(range(num_envs))
        if nthread is None:
            nthread = min(os.cpu_count() or 1, num_envs)
        self.nthread = max(1, min(nthread, num_envs))
        """Threads, the calling one included."""
        self._chunks = [c for c in np.array_split(np.arange(num_envs), self.nthread) if c.size]
        self._pool = ThreadPoolExecutor(self.nthread - 1) if self.nthread > 1 else None

    # -- state -----------------------------------------------------------------------------------------------
    @property
    def qpos(self) -> torch.Tensor:
        """Positions (a view of the gathered array; write through :meth:`reset`). Shape: ``[N, nq]``, float64."""
        return self._views["qpos"]

    @property
    def qvel(self) -> torch.Tensor:
        """Velocities (a view of the gathered array). Shape: ``[N, nv]``, float64."""
        return self._views["qvel"]

    def _gather(self, rows: Sequence[int] | np.ndarray) -> None:
        for i in rows:
            for dst, src in self._pairs[i]:
                np.copyto(dst, src)

    def reset(self, ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        """Reset envs ``ids`` ``[n]`` to ``qpos`` ``[n, nq]``, ``qvel`` ``[n, nv]`` as Gymnasium does.

        ``mj_resetData``, the state written, ``mj_forward``: a loop over the reset envs only.
        """
        rows = ids.cpu().numpy()
        q = qpos.detach().cpu().double().numpy()
        v = qvel.detach().cpu().double().numpy()
        for k, i in enumerate(rows):
            model, data = self.models[i], self.datas[i]
            mujoco.mj_resetData(model, data)
            data.qpos[:] = q[k]
            data.qvel[:] = v[k]
            mujoco.mj_forward(model, data)
        self._gather(rows)

    def set_qvel(self, ids: torch.Tensor, qvel: torch.Tensor) -> None:
        """Overwrite the velocities of envs ``ids`` ``[n]`` with ``qvel`` ``[n, nv]``."""
        rows = ids.cpu().numpy()
        v = qvel.detach().cpu().double().numpy()
        for k, i in enumerate(rows):
            self.datas[i].qvel[:] = v[k]
        self._arrays["qvel"][rows] = v

    def set_warmstart(self, ids: torch.Tensor, qacc_warmstart: torch.Tensor) -> None:
        """Overwrite the solver warm start of envs ``ids`` ``[n]`` with ``qacc_warmstart`` ``[n, nv]``."""
        w = qacc_warmstart.detach().cpu().double().numpy()
        for k, i in enumerate(ids.cpu().numpy()):
            self.datas[i].qacc_warmstart[:] = w[k]

    def set_model_field(self, name: str, ids: torch.Tensor, values: torch.Tensor) -> None:
        """Give envs ``ids`` ``[n]`` their own values ``[n, ...]`` of the ``MjModel`` field ``name``.

        Raises:
            ValueError: The backend was built without ``per_env_models``.
        """
        if self.models[0] is self.model:
            raise ValueError("per-env model fields need ThreadedDataBackend(per_env_models=True)")
        rows, v = ids.cpu().numpy(), values.detach().cpu().double().numpy()
        for k, i in enumerate(rows):  # at resets only
            getattr(self.models[i], name)[...] = v[k]

    # -- stepping --------------------------------------------------------------------------------------------
    def _run(self, chunk: np.ndarray, substeps: int) -> None:
        models, datas, ctrl, diverged, warnings = self.models, self.datas, self._ctrl, self._diverged, self._warnings
        pairs, copyto = self._pairs, np.copyto
        qpos_w, qvel_w, qacc_w = DIVERGENCE_WARNINGS
        for i in chunk:
            model, data, counts = models[i], datas[i], warnings[i]
            data.ctrl[:] = ctrl[i]
            before = counts[qpos_w] + counts[qvel_w] + counts[qacc_w]
            mujoco.mj_step(model, data, nstep=substeps)
            if self.post_constraint:
                mujoco.mj_rnePostConstraint(model, data)
            diverged[i] = counts[qpos_w] + counts[qvel_w] + counts[qacc_w] > before
            for dst, src in pairs[i]:
                copyto(dst, src)

    def step(self, ctrl: torch.Tensor, substeps: int) -> torch.Tensor:
        """Set the controls to ``ctrl`` ``[N, nu]`` and step every env ``substeps`` times (then post-constraint).

        Returns:
            Which envs diverged (MuJoCo reset them). Shape: ``[N]``, bool.
        """
        self._ctrl[:] = ctrl.detach().cpu().double().numpy()
        self._diverged[:] = False
        if self._pool is None:
            self._run(self._chunks[0], substeps)
        else:
            futures = [self._pool.submit(self._run, chunk, substeps) for chunk in self._chunks[1:]]
            self._run(self._chunks[0], substeps)
            for future in futures:
                future.result()
        return torch.from_numpy(self._diverged.copy())

    def close(self) -> None:
        """Stop the worker threads."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
