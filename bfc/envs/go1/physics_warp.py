"""The GPU physics backend: ``N`` Go1s in one batched mujoco-warp (MJWarp) model, state kept as torch views.

The shared :class:`~bfc.envs.mujoco_batched.warp.WarpBackend` holds the batched model, the torch views and
resets; this class adds the Go1's PD gains, its per-env parameters and what a step reports.

Same model as :class:`~bfc.envs.go1.physics.MujocoCpuBackend` (:func:`~bfc.envs.go1.model.build_model` with
the PD law in the actuators), same per-env parameters, same outputs; what differs:

- **Where it runs.** On the warp device matching the torch device it is given (``cuda:k`` on a GPU, ``cpu``
  through warp's CPU kernels, which is how the default tests run it). ``qpos``, ``qvel``, ``ctrl`` and
  ``sensordata`` are torch views of the warp arrays (``wp.to_torch``, zero-copy), so observations, rewards
  and the barrier stay on the device: nothing goes through the host in :meth:`WarpBackend.step`. On CUDA,
  warp launches on torch's current stream so the two never race.
- **Batched parameters.** Friction, trunk mass, trunk COM and the actuator gains are model fields with a
  leading ``[N]`` world dimension (``put_model(batch_sizes=...)``), written with one indexed torch
  assignment per field for the envs being reset: no per-env Python loop, unlike the CPU backend.
- **Precision.** MJWarp computes in float32 (the CPU backend in float64). :attr:`WarpBackend.qpos` and the
  step outputs are float32; over a few control periods trajectories agree to about 1e-3 (the parity test
  in ``tests/envs/test_go1_warp.py`` states the tolerances), and they drift apart over seconds on contact,
  as any two float formats of a chaotic system do.
- **Solver warm start** is zeroed at the start of every :meth:`WarpBackend.step`, as ``mujoco.rollout``
  does on the CPU, so both backends solve the same problem from the same start.

Every mass change leaves MuJoCo's derived constants (``body_subtreemass``, ``*_invweight0``) at their
nominal values, on both backends alike (the CPU backend does not call ``mj_setConst`` either).

The first step compiles warp's kernels (about 25 s on the CPU, cached in ``~/.cache/warp`` afterwards).
"""

from __future__ import annotations

import numpy as np
import torch

from bfc.envs.go1.model import NUM_JOINTS, build_model
from bfc.envs.go1.physics import ModelLayout, PhysicsParams, PhysicsStep
from bfc.envs.mujoco_batched.warp import WarpBackend as _SharedWarpBackend

__all__ = ["WarpBackend"]

_BATCHED_FIELDS = ("geom_friction", "body_mass", "body_ipos", "actuator_gainprm", "actuator_biasprm")
"""Model fields that differ per env (domain randomisation)."""


class WarpBackend(_SharedWarpBackend):
    """``N`` Go1s stepped by mujoco-warp on ``device`` (see the module docstring).

    Args:
        num_envs: Number of envs ``N`` (MJWarp worlds).
        device: Torch device; warp runs on the matching device (``cpu`` or ``cuda:k``).
        kp: Initial stiffness of every env until :meth:`set_params` (N m / rad).
        kd: Initial damping (N m s / rad).
        nconmax: Contacts allocated per world (the feet and trunk make at most 8 with the floor).
        njmax: Constraint rows allocated per world (3 per elliptic contact plus joint limits).

    Example:
        >>> backend = WarpBackend(num_envs=2)
        >>> out = backend.step(torch.zeros(2, 12), substeps=4)
        >>> tuple(out.joint_pos.shape), out.joint_pos.dtype, out.contacts.dtype
        ((5, 2, 12), torch.float32, torch.bool)
    """

    def __init__(
        self,
        num_envs: int,
        device: str | torch.device = "cpu",
        kp: float = 20.0,
        kd: float = 0.5,
        nconmax: int = 32,
        njmax: int = 96,
    ) -> None:
        super().__init__(
            build_model(pd_in_physics=True), num_envs, device, batched_fields=_BATCHED_FIELDS, nconmax=nconmax,
            njmax=njmax, keyframe="home",
        )  # fmt: skip
        layout = ModelLayout.of(self.base_model)
        self._layout = layout
        self._friction = self.model_field("geom_friction")  # [N, ngeom, 3]
        self._body_mass = self.model_field("body_mass")  # [N, nbody]
        self._body_ipos = self.model_field("body_ipos")  # [N, nbody, 3]
        self._gain = self.model_field("actuator_gainprm")  # [N, nu, 10]
        self._bias = self.model_field("actuator_biasprm")  # [N, nu, 10]

        dev = self.device
        self._contact_cols = torch.as_tensor(layout.contact_cols, device=dev)
        self._torque_cols = torch.as_tensor(layout.torque_cols, device=dev)
        self._friction_geoms = torch.as_tensor(layout.friction_geoms, device=dev)
        self._trunk_com = torch.as_tensor(layout.trunk_com, dtype=torch.float32, device=dev)
        self._kp = torch.full((num_envs, NUM_JOINTS), float(kp), device=dev)
        self._kd = torch.full((num_envs, NUM_JOINTS), float(kd), device=dev)
        self._strength = torch.ones(num_envs, NUM_JOINTS, device=dev)
        self._write_gains(torch.arange(num_envs, device=dev))

    # -- parameters ------------------------------------------------------------------------------------------
    def _write_gains(self, rows: torch.Tensor) -> None:
        stiffness = self._strength[rows] * self._kp[rows]  # [n, 12]
        self._gain[rows, :, 0] = stiffness
        self._bias[rows, :, 1] = -stiffness
        self._bias[rows, :, 2] = -self._strength[rows] * self._kd[rows]

    def set_params(self, ids: torch.Tensor, params: PhysicsParams) -> None:
        """Write per-env parameters of envs ``ids`` ``[n]`` into the batched model fields (no Python loop)."""
        dev, rows = self.device, ids.to(self.device)
        trunk = self._layout.trunk

        def f32(t: torch.Tensor) -> torch.Tensor:
            return t.detach().to(dev, torch.float32)

        self._friction[rows[:, None], self._friction_geoms[None, :], 0] = f32(params.friction)[:, None]
        self._body_mass[rows, trunk] = self._layout.trunk_mass + f32(params.added_mass)
        self._body_ipos[rows, trunk] = self._trunk_com + f32(params.com_offset)
        self._kp[rows] = f32(params.kp)
        self._kd[rows] = f32(params.kd)
        self._strength[rows] = f32(params.motor_strength)
        self._write_gains(rows)

    def model_params(self, env: int) -> dict[str, np.ndarray]:
        """The parameters env ``env``'s model holds (the same keys as the CPU backend's, for tests)."""
        trunk = self._layout.trunk
        return {
            "friction": self._friction[env, self._friction_geoms, 0].cpu().double().numpy(),
            "trunk_mass": self._body_mass[env, trunk].cpu().double().numpy(),
            "trunk_com": self._body_ipos[env, trunk].cpu().double().numpy(),
            "kp": self._kp[env].cpu().double().numpy(),
            "kd": self._kd[env].cpu().double().numpy(),
            "motor_strength": self._strength[env].cpu().double().numpy(),
            "actuator_gain": self._gain[env, :, 0].cpu().double().numpy(),
            "actuator_bias": self._bias[env, :, :3].cpu().double().numpy(),
        }

    # -- stepping --------------------------------------------------------------------------------------------
    def step(self, q_target: torch.Tensor, substeps: int) -> PhysicsStep:
        """Advance ``substeps`` physics steps holding joint targets ``q_target`` ``[N, 12]`` (on the device)."""
        n, dev = self.num_envs, self.device
        joint_pos = torch.empty(substeps + 1, n, NUM_JOINTS, device=dev)
        sensors = torch.empty(substeps, n, self._sensordata.shape[1], device=dev)
        with self._scope():
            self._ctrl.copy_(q_target.detach().to(dev, torch.float32))
            self._warmstart.zero_()  # as mujoco.rollout: every policy step starts the solver cold
            joint_pos[0] = self._qpos[:, 7:]
            for k in range(substeps):
                self._mjw.step(self._model, self._data)
                joint_pos[k + 1] = self._qpos[:, 7:]
                sensors[k] = self._sensordata  # computed before integration: the state at the substep's start
        return PhysicsStep(
            joint_pos=joint_pos,
            joint_torque=sensors[:, :, self._torque_cols],
            contacts=sensors[:, :, self._contact_cols] > 0.0,
        )
