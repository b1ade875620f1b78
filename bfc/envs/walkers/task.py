"""A walker's task in torch: observation, forward position, health (termination), contact cost and reset noise.

Each function is the batched form of the corresponding lines of Gymnasium's v5 env (``_get_obs``,
``step``'s position before / after, ``is_healthy``, ``contact_cost``, ``reset_model``), computed on the
backend's tensors in its dtype (float64 on the CPU backend, so values equal Gymnasium's to rounding).

The physics fields they read follow ``MjData`` after ``mj_step``: ``qpos`` and ``qvel`` are the new state,
derived fields (``xpos``, ``xipos``, ``cinert``, ``cvel``, ``qfrc_actuator``, ``cfrc_ext``) describe the state
before the last physics substep. At a reset Gymnasium's ``mj_resetData`` zeroes ``cfrc_ext`` and its
``mj_forward`` does not recompute it, so the reset observation holds zeros there (``at_reset``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
import torch

from bfc.envs.walkers.spec import WalkerSpec
from bfc.errors import BfcSpecError

__all__ = ["WalkerTask"]

_CINERT = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz", "mx", "my", "mz", "m")
_SPATIAL = ("wx", "wy", "wz", "vx", "vy", "vz")
_FORCE = ("tx", "ty", "tz", "fx", "fy", "fz")
_FREE_QPOS = ("x", "y", "z", "qw", "qx", "qy", "qz")
_FREE_QVEL = ("vx", "vy", "vz", "wx", "wy", "wz")


def _dof_names(model: mujoco.MjModel) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Names of the ``qpos`` and ``qvel`` entries (a free joint ``root`` gives ``root_x`` ... ``root_wz``)."""
    qpos, qvel = [""] * model.nq, [""] * model.nv
    for j in range(model.njnt):
        name, kind = model.joint(j).name, int(model.jnt_type[j])
        qa, va = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
        if kind == mujoco.mjtJoint.mjJNT_FREE:
            qpos[qa : qa + 7] = [f"{name}_{s}" for s in _FREE_QPOS]
            qvel[va : va + 6] = [f"{name}_{s}" for s in _FREE_QVEL]
        elif kind == mujoco.mjtJoint.mjJNT_BALL:
            qpos[qa : qa + 4] = [f"{name}_q{s}" for s in "wxyz"]
            qvel[va : va + 3] = [f"{name}_w{s}" for s in "xyz"]
        else:
            qpos[qa] = name
            qvel[va] = f"{name}_vel"
    return tuple(qpos), tuple(qvel)


class WalkerTask:
    """One walker's MDP with its resolved Gymnasium parameters (see the module docstring).

    Args:
        spec: Which walker.
        model: Its compiled model.
        params: Gymnasium's parameters (:func:`~bfc.envs.walkers.spec.resolve_kwargs`).
    """

    def __init__(self, spec: WalkerSpec, model: mujoco.MjModel, params: Mapping[str, Any]) -> None:
        self.spec = spec
        self.params = dict(params)
        p = self.params
        self.nq, self.nv, self.nu, self.nbody = int(model.nq), int(model.nv), int(model.nu), int(model.nbody)
        self.skip = spec.skipped_qpos if p["exclude_current_positions_from_observation"] else 0
        self.init_qpos = model.qpos0.copy()
        """Gymnasium's ``init_qpos`` (the model's ``qpos0``). Shape: ``[nq]``."""
        self.init_qvel = np.zeros(model.nv)
        self.body_mass = model.body_mass.copy()
        self.main_body = self._main_body(model) if spec.forward == "body" else 0
        self.obs_parts = self._parts()
        """``(name, width)`` of each observation block, in order."""
        self.num_obs = sum(width for _, width in self.obs_parts)
        self.fields = self._fields()
        """Derived ``MjData`` fields the task reads (for the backend to bind)."""
        self.obs_names = self._names(model)
        """Name of every observation entry. Length: ``num_obs``."""
        self._open_box = self._healthy_box() if spec.healthy in {"hopper", "walker2d", "humanoid"} else None
        self._boxes: dict[tuple[torch.device, torch.dtype], tuple[torch.Tensor, torch.Tensor, torch.Tensor]] = {}

    # -- structure --------------------------------------------------------------------------------------------
    def _main_body(self, model: mujoco.MjModel) -> int:
        main = self.params["main_body"]
        try:
            return int(model.body(main).id)
        except (KeyError, IndexError, TypeError, ValueError):
            raise BfcSpecError(
                f"{self.spec.env_id}: main_body {main!r} is not a body of the model",
                field="env.kwargs.main_body",
                fix="give a body name or id of the model (Gymnasium's default: 1, the torso)",
            ) from None

    def _include(self, flag: str) -> bool:
        return bool(self.params.get(flag, False))

    def _parts(self) -> tuple[tuple[str, int], ...]:
        nb = self.nbody - 1
        parts = [("qpos", self.nq - self.skip), ("qvel", self.nv)]
        if self.spec.name == "Ant" and self._include("include_cfrc_ext_in_observation"):
            parts.append(("cfrc_ext", 6 * nb))
        if self.spec.name == "Humanoid":
            for flag, part, width in (
                ("include_cinert_in_observation", "cinert", 10 * nb),
                ("include_cvel_in_observation", "cvel", 6 * nb),
                ("include_qfrc_actuator_in_observation", "qfrc_actuator", self.nv - 6),
                ("include_cfrc_ext_in_observation", "cfrc_ext", 6 * nb),
            ):
                if self._include(flag):
                    parts.append((part, width))
        return tuple(parts)

    def _fields(self) -> tuple[str, ...]:
        fields = {name for name, _ in self.obs_parts if name not in {"qpos", "qvel"}}
        if self.spec.contact is not None:
            fields.add("cfrc_ext")
        if self.spec.forward == "body":
            fields.add("xpos")
        if self.spec.forward == "mass_centre":
            fields.add("xipos")
        return tuple(sorted(fields))

    def _names(self, model: mujoco.MjModel) -> tuple[str, ...]:
        qpos, qvel = _dof_names(model)
        bodies = [model.body(b).name or f"body{b}" for b in range(1, self.nbody)]
        names: list[str] = []
        for part, _ in self.obs_parts:
            if part == "qpos":
                names += qpos[self.skip :]
            elif part == "qvel":
                names += qvel
            elif part == "qfrc_actuator":
                names += [f"qfrc_actuator_{n.removesuffix('_vel')}" for n in qvel[6:]]
            else:
                suffixes = {"cinert": _CINERT, "cvel": _SPATIAL, "cfrc_ext": _FORCE}[part]
                names += [f"{part}_{b}_{s}" for b in bodies for s in suffixes]
        return tuple(names)

    def _healthy_box(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Gymnasium's strict healthy tests as one open box ``low < x[cols] < high`` over ``x = [qpos, qvel]``.

        Hopper tests ``qpos[1]`` (z), ``qpos[2]`` (angle, also in the state range) and ``[qpos[2:], qvel]``
        (state range); Walker2d ``qpos[1]`` and ``qpos[2]``; Humanoid ``qpos[2]`` (z). Two strict tests of one
        entry are one test against the tighter ends.
        """
        p, kind = self.params, self.spec.healthy
        low = np.full(self.nq + self.nv, -np.inf)
        high = np.full(self.nq + self.nv, np.inf)
        tested = np.zeros(self.nq + self.nv, dtype=bool)

        def bound(cols: slice | int, ends: tuple[float, float]) -> None:
            low[cols] = np.maximum(low[cols], ends[0])
            high[cols] = np.minimum(high[cols], ends[1])
            tested[cols] = True

        if kind == "humanoid":
            bound(2, p["healthy_z_range"])
        else:
            bound(1, p["healthy_z_range"])
            bound(2, p["healthy_angle_range"])
            if kind == "hopper":
                bound(slice(2, None), p["healthy_state_range"])
        cols = np.flatnonzero(tested)
        return torch.as_tensor(cols), torch.as_tensor(low[cols]), torch.as_tensor(high[cols])

    # -- MDP --------------------------------------------------------------------------------------------------
    def observe(
        self,
        qpos: torch.Tensor,
        qvel: torch.Tensor,
        fields: Mapping[str, torch.Tensor],
        at_reset: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Gymnasium's ``_get_obs``, batched.

        Args:
            qpos: ``[n, nq]``.
            qvel: ``[n, nv]``.
            fields: Derived fields, each ``[n, ...]`` (``cfrc_ext`` ``[n, nbody, 6]``, ...).
            at_reset: Rows just reset (their ``cfrc_ext`` reads 0, see the module docstring). Shape: ``[n]``, bool.

        Returns:
            Observations. Shape: ``[n, num_obs]``.
        """
        n = qpos.shape[0]
        blocks = []
        for part, _ in self.obs_parts:
            if part == "qpos":
                blocks.append(qpos[:, self.skip :])
            elif part == "qvel":
                clip = self.spec.qvel_clip
                blocks.append(qvel if clip is None else torch.clamp(qvel, -clip, clip))
            elif part == "qfrc_actuator":
                blocks.append(fields["qfrc_actuator"][:, 6:])
            else:
                values = fields[part][:, 1:].reshape(n, -1)
                if part == "cfrc_ext":
                    if self.spec.contact == "ant":
                        values = torch.clamp(values, *self.params["contact_force_range"])
                    if at_reset is not None:
                        values = values.masked_fill(at_reset[:, None], 0.0)
                blocks.append(values)
        return torch.cat(blocks, dim=1)

    def position(self, qpos: torch.Tensor, fields: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """The ``(x, y)`` whose change over ``dt`` is the forward velocity (``y`` 0 for the planar walkers).

        Returns:
            A new tensor (never a view of the backend's fields). Shape: ``[n, 2]``.
        """
        if self.spec.forward == "qpos":
            return torch.stack([qpos[:, 0], torch.zeros_like(qpos[:, 0])], dim=1)
        if self.spec.forward == "body":
            return fields["xpos"][:, self.main_body, :2].clone()
        mass = torch.as_tensor(self.body_mass, dtype=qpos.dtype, device=qpos.device)
        xipos = fields["xipos"]  # [n, nbody, 3]
        return (mass[None, :, None] * xipos).sum(dim=1)[:, :2] / mass.sum()

    def healthy(self, qpos: torch.Tensor, qvel: torch.Tensor) -> torch.Tensor:
        """Gymnasium's ``is_healthy`` (all ``True`` for HalfCheetah). Shape: ``[n]``, bool."""
        kind = self.spec.healthy
        if kind is None:
            return torch.ones(qpos.shape[0], dtype=torch.bool, device=qpos.device)
        if kind == "ant":  # inclusive, and the whole state finite
            lo_z, hi_z = self.params["healthy_z_range"]
            z = qpos[:, 2]
            finite = torch.isfinite(qpos).all(dim=1) & torch.isfinite(qvel).all(dim=1)
            return finite & (lo_z <= z) & (z <= hi_z)
        key = (qpos.device, qpos.dtype)
        if key not in self._boxes:  # the box on the backend's device and dtype, made once
            cols, low, high = self._open_box  # type: ignore[misc]
            self._boxes[key] = (cols.to(qpos.device), low.to(qpos.device, qpos.dtype), high.to(qpos.device, qpos.dtype))
        cols, low, high = self._boxes[key]
        x = torch.cat([qpos, qvel], dim=1)[:, cols]
        return ((low < x) & (x < high)).all(dim=1)

    def contact_cost(self, fields: Mapping[str, torch.Tensor]) -> torch.Tensor | None:
        """Gymnasium's ``contact_cost`` (``None`` for the walkers without one). Shape: ``[n]``."""
        p = self.params
        if self.spec.contact == "ant":
            forces = torch.clamp(fields["cfrc_ext"], *p["contact_force_range"])
            return p["contact_cost_weight"] * forces.square().sum(dim=(1, 2))
        if self.spec.contact == "humanoid":
            cost = p["contact_cost_weight"] * fields["cfrc_ext"].square().sum(dim=(1, 2))
            return torch.clamp(cost, *p["contact_cost_range"])
        return None

    def reset_state(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Gymnasium's ``reset_model`` noise for ``n`` envs, drawn in its order (all ``qpos``, then all ``qvel``).

        For ``n = 1`` the draws are Gymnasium's own, so a generator seeded as Gymnasium seeds ``np_random`` gives
        its reset state exactly.

        Returns:
            ``qpos`` ``[n, nq]`` and ``qvel`` ``[n, nv]``, float64.
        """
        scale = float(self.params["reset_noise_scale"])
        qpos = self.init_qpos + rng.uniform(low=-scale, high=scale, size=(n, self.nq))
        if self.spec.reset_qvel == "normal":
            qvel = self.init_qvel + scale * rng.standard_normal((n, self.nv))
        else:
            qvel = self.init_qvel + rng.uniform(low=-scale, high=scale, size=(n, self.nv))
        return qpos, qvel
