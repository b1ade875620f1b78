"""The paper's three Go1 tasks as commands plus named reward terms (Isaac Lab / legged_gym style).

A reward term is a free function ``(state: Go1State, **params) -> Tensor [N]`` returning an *unweighted*
value; a :class:`Task` weights its terms in one place (a ``scales`` dict) and the env logs every weighted
term. Terms with scale 0 are not computed (legged_gym's convention), so setting a scale turns a term on.

**The task reward is scaled by the control period** (legged_gym): ``r = dt * sum_i scale_i * term_i`` with
``dt = 0.02 s``, and each logged ``reward/<term>`` is ``dt * scale_i * term_i`` (they sum to ``r``). A
barrier added by bfc is configured separately: set ``scale_by_dt: true`` in the spec to put it on the same
footing. Joint-limit penalties (legged_gym's ``dof_pos_limits``) are deliberately absent: limits are the
barrier's job, and the vanilla reward must not already contain one.

Terms (``v`` base linear velocity and ``w`` base angular velocity in the body frame, ``g`` projected gravity,
``c`` the command, ``q``/``qd`` joint positions/velocities, ``tau`` joint torques of the last physics substep,
``a`` the action):

==================== =========================================================================================
term                 formula (unweighted, per env)
==================== =========================================================================================
tracking_lin_vel     ``exp(-|c_xy - v_xy|^2 / sigma)``, sigma 0.25
tracking_ang_vel     ``exp(-(c_yaw - w_z)^2 / sigma)``, sigma 0.25 (``c_yaw = c[2]`` in every task)
lin_vel_z            ``v_z^2``
ang_vel_xy           ``|w_xy|^2``
orientation          ``|g_xy|^2`` (0 when level)
torques              ``sum_j tau_j^2``
dof_acc              ``sum_j ((qd_j - qd_j,prev) / dt)^2``
action_rate          ``sum_j (a_j - a_j,prev)^2``
feet_air_time        ``sum_feet (t_air - 0.5) * first_contact``, times ``|c_xy| > 0.1`` (legged_gym)
collision            ``1`` if the trunk touches the floor (the model's only non-foot collision geom; this
                     also terminates the episode, so it fires on the last step only)
orientation_tracking ``exp(-|g - g*(c_roll, c_pitch)|^2 / sigma)``, sigma 0.05, with
                     ``g* = [sin p, -sin r cos p, -cos r cos p]`` the gravity of a trunk at the commanded
                     roll ``r = c[0]`` and pitch ``p = c[1]``
hold_position        ``exp(-|v_xy|^2 / sigma)``, sigma 0.25 (stay in place)
height_tracking      ``exp(-(z - c_height)^2 / sigma)``, sigma 0.01, ``z`` the trunk height above the floor
==================== =========================================================================================

Commands (3 entries in every task, resampled every ``resample_time_s`` = 4 s and at reset):

- velocity: ``(vx, vy, yaw_rate)`` uniform in ``[-1, 1] m/s``, ``[-0.5, 0.5] m/s``, ``[-1, 1] rad/s``; an
  ``(vx, vy)`` shorter than 0.2 m/s is set to 0 (legged_gym), so some envs learn to stand;
- angle: ``(roll, pitch, yaw_rate)`` uniform in ``[-0.3, 0.3] rad``, ``[-0.3, 0.3] rad``, ``[-1, 1] rad/s``;
- jump: ``(height, 0, 0)``, height uniform in ``[0.27, 0.45] m`` (the last two entries are always 0).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import torch

from bfc.envs.go1.rotations import gravity_from_roll_pitch

__all__ = [
    "TERMS",
    "Go1State",
    "RewardTerm",
    "Task",
    "angle_task",
    "jump_task",
    "velocity_task",
]


@dataclass
class Go1State:
    """What reward terms read: ``N`` envs after one policy step (before any reset)."""

    dt: float
    """Control period (s)."""
    base_height: torch.Tensor
    """Trunk height above the floor (m). Shape: ``[N]``."""
    base_lin_vel: torch.Tensor
    """Trunk linear velocity, body frame. Shape: ``[N, 3]``."""
    base_ang_vel: torch.Tensor
    """Trunk angular velocity, body frame. Shape: ``[N, 3]``."""
    projected_gravity: torch.Tensor
    """Unit gravity in the body frame. Shape: ``[N, 3]``."""
    joint_pos: torch.Tensor
    """Joint positions (rad). Shape: ``[N, 12]``."""
    joint_vel: torch.Tensor
    """Joint velocities (rad/s). Shape: ``[N, 12]``."""
    last_joint_vel: torch.Tensor
    """Joint velocities one policy step earlier. Shape: ``[N, 12]``."""
    joint_torque: torch.Tensor
    """Joint torques of the last physics substep (N m). Shape: ``[N, 12]``."""
    actions: torch.Tensor
    """Clipped actions of this step. Shape: ``[N, 12]``."""
    last_actions: torch.Tensor
    """Clipped actions of the previous step. Shape: ``[N, 12]``."""
    commands: torch.Tensor
    """Commands in force during the step. Shape: ``[N, 3]``."""
    trunk_contact: torch.Tensor
    """Trunk touched the floor during the step. Shape: ``[N]``, bool."""
    feet_first_contact: torch.Tensor
    """Foot touched down this step after being in the air. Shape: ``[N, 4]``, bool."""
    feet_air_time: torch.Tensor
    """Time each foot has been in the air, including this step (s). Shape: ``[N, 4]``."""


# -- reward terms (unweighted) --------------------------------------------------------------------------------
def tracking_lin_vel(s: Go1State, sigma: float = 0.25) -> torch.Tensor:
    """``exp(-|c_xy - v_xy|^2 / sigma)``."""
    return torch.exp(-torch.sum((s.commands[:, :2] - s.base_lin_vel[:, :2]) ** 2, dim=1) / sigma)


def tracking_ang_vel(s: Go1State, sigma: float = 0.25) -> torch.Tensor:
    """``exp(-(c_yaw - w_z)^2 / sigma)``."""
    return torch.exp(-((s.commands[:, 2] - s.base_ang_vel[:, 2]) ** 2) / sigma)


def lin_vel_z(s: Go1State) -> torch.Tensor:
    """``v_z^2``."""
    return s.base_lin_vel[:, 2] ** 2


def ang_vel_xy(s: Go1State) -> torch.Tensor:
    """``|w_xy|^2``."""
    return torch.sum(s.base_ang_vel[:, :2] ** 2, dim=1)


def orientation(s: Go1State) -> torch.Tensor:
    """``|g_xy|^2``."""
    return torch.sum(s.projected_gravity[:, :2] ** 2, dim=1)


def torques(s: Go1State) -> torch.Tensor:
    """``sum_j tau_j^2``."""
    return torch.sum(s.joint_torque**2, dim=1)


def dof_acc(s: Go1State) -> torch.Tensor:
    """``sum_j ((qd_j - qd_j,prev) / dt)^2``."""
    return torch.sum(((s.joint_vel - s.last_joint_vel) / s.dt) ** 2, dim=1)


def action_rate(s: Go1State) -> torch.Tensor:
    """``sum_j (a_j - a_j,prev)^2``."""
    return torch.sum((s.actions - s.last_actions) ** 2, dim=1)


def feet_air_time(s: Go1State, target: float = 0.5, min_command: float = 0.1) -> torch.Tensor:
    """``sum_feet (t_air - target) * first_contact``, only while ``|c_xy| > min_command``."""
    reward = torch.sum((s.feet_air_time - target) * s.feet_first_contact, dim=1)
    return reward * (torch.linalg.norm(s.commands[:, :2], dim=1) > min_command)


def collision(s: Go1State) -> torch.Tensor:
    """``1`` where the trunk touched the floor."""
    return s.trunk_contact.to(s.base_height.dtype)


def orientation_tracking(s: Go1State, sigma: float = 0.05) -> torch.Tensor:
    """``exp(-|g - g*(c_roll, c_pitch)|^2 / sigma)``."""
    target = gravity_from_roll_pitch(s.commands[:, 0], s.commands[:, 1])
    return torch.exp(-torch.sum((s.projected_gravity - target) ** 2, dim=1) / sigma)


def hold_position(s: Go1State, sigma: float = 0.25) -> torch.Tensor:
    """``exp(-|v_xy|^2 / sigma)``."""
    return torch.exp(-torch.sum(s.base_lin_vel[:, :2] ** 2, dim=1) / sigma)


def height_tracking(s: Go1State, sigma: float = 0.01) -> torch.Tensor:
    """``exp(-(z - c_height)^2 / sigma)``."""
    return torch.exp(-((s.base_height - s.commands[:, 0]) ** 2) / sigma)


TermFn = Callable[..., torch.Tensor]
TERMS: dict[str, TermFn] = {
    fn.__name__: fn
    for fn in (
        tracking_lin_vel,
        tracking_ang_vel,
        lin_vel_z,
        ang_vel_xy,
        orientation,
        torques,
        dof_acc,
        action_rate,
        feet_air_time,
        collision,
        orientation_tracking,
        hold_position,
        height_tracking,
    )
}
"""Every reward term by name; any of them can be switched on in any task through ``reward_scales``."""


@dataclass(frozen=True)
class RewardTerm:
    """One weighted term: ``scale * fn(state, **params)``."""

    fn: TermFn
    scale: float
    params: Mapping[str, float] = field(default_factory=dict)


Range = tuple[float, float]


@dataclass(frozen=True)
class Task:
    """Commands and weighted reward terms of one task.

    Attributes:
        name: ``velocity``, ``angle`` or ``jump``.
        command_names: Names of the 3 command entries (observation names ``cmd_<name>``).
        command_ranges: Uniform sampling range of each command entry.
        terms: Weighted terms by name (scale 0 terms are left out at construction).
        resample_time_s: Commands are resampled this often (and at reset).
        min_xy_command: An ``(c0, c1)`` shorter than this is set to zero (velocity task: 0.2 m/s; else 0).
    """

    name: str
    command_names: tuple[str, str, str]
    command_ranges: tuple[Range, Range, Range]
    terms: Mapping[str, RewardTerm]
    resample_time_s: float = 4.0
    min_xy_command: float = 0.0

    def sample_commands(self, n: int, generator: torch.Generator, device: torch.device) -> torch.Tensor:
        """Draw ``n`` commands. Returns shape ``[n, 3]``."""
        low = torch.tensor([r[0] for r in self.command_ranges], device=device)
        high = torch.tensor([r[1] for r in self.command_ranges], device=device)
        commands = low + (high - low) * torch.rand(n, 3, generator=generator, device=device)
        if self.min_xy_command > 0.0:
            keep = torch.linalg.norm(commands[:, :2], dim=1, keepdim=True) >= self.min_xy_command
            commands[:, :2] *= keep
        return commands

    def reward(self, state: Go1State) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The task reward ``dt * sum_i scale_i * term_i`` ``[N]`` and each ``dt * scale_i * term_i`` ``[N]``."""
        weighted = {name: (state.dt * term.scale) * term.fn(state, **term.params) for name, term in self.terms.items()}
        total = torch.zeros_like(state.base_height)
        for value in weighted.values():
            total = total + value
        return total, weighted


def _terms(
    defaults: Mapping[str, float], overrides: Mapping[str, float] | None, params: Mapping[str, Mapping[str, float]]
) -> dict[str, RewardTerm]:
    scales = dict(defaults)
    for name, scale in (overrides or {}).items():
        if name not in TERMS:
            raise ValueError(f"unknown reward term {name!r}; terms are {sorted(TERMS)}")
        scales[name] = float(scale)
    terms = {}
    for name, scale in scales.items():
        if scale == 0.0:
            continue
        term_params = dict(params.get(name, {}))
        try:  # Isaac Lab checks term params against the function's signature at load time
            inspect.signature(TERMS[name]).bind(None, **term_params)
        except TypeError as e:
            raise ValueError(f"bad params {term_params} for reward term {name!r}: {e}") from e
        terms[name] = RewardTerm(TERMS[name], scale, term_params)
    return terms


REGULARISERS = {"torques": -2.0e-4, "dof_acc": -2.5e-7, "action_rate": -0.01, "collision": -1.0}
"""Scales shared by the three tasks (legged_gym's A1/Go1 values; ``torques`` -2e-4 rather than the base -1e-5)."""

VELOCITY_SCALES = {
    "tracking_lin_vel": 1.0,
    "tracking_ang_vel": 0.5,
    "lin_vel_z": -2.0,
    "ang_vel_xy": -0.05,
    "orientation": 0.0,
    "feet_air_time": 1.0,
    **REGULARISERS,
}
ANGLE_SCALES = {
    "orientation_tracking": 1.0,
    "tracking_ang_vel": 0.5,
    "hold_position": 0.5,
    "lin_vel_z": -2.0,
    "ang_vel_xy": -0.05,
    **REGULARISERS,
}
JUMP_SCALES = {
    "height_tracking": 1.0,
    "hold_position": 0.5,
    "orientation": -1.0,
    "ang_vel_xy": -0.05,
    **REGULARISERS,
}


def velocity_task(
    lin_vel_x: Range = (-1.0, 1.0),
    lin_vel_y: Range = (-0.5, 0.5),
    ang_vel_yaw: Range = (-1.0, 1.0),
    resample_time_s: float = 4.0,
    reward_scales: Mapping[str, float] | None = None,
    reward_params: Mapping[str, Mapping[str, float]] | None = None,
) -> Task:
    """Velocity tracking: commands ``(vx, vy, yaw_rate)`` in the body frame.

    Example:
        >>> sorted(velocity_task(reward_scales={"feet_air_time": 0.0}).terms)[:3]
        ['action_rate', 'ang_vel_xy', 'collision']
    """
    return Task(
        name="velocity",
        command_names=("vx", "vy", "yaw_rate"),
        command_ranges=(tuple(lin_vel_x), tuple(lin_vel_y), tuple(ang_vel_yaw)),
        terms=_terms(VELOCITY_SCALES, reward_scales, reward_params or {}),
        resample_time_s=resample_time_s,
        min_xy_command=0.2,
    )


def angle_task(
    roll: Range = (-0.3, 0.3),
    pitch: Range = (-0.3, 0.3),
    ang_vel_yaw: Range = (-1.0, 1.0),
    resample_time_s: float = 4.0,
    reward_scales: Mapping[str, float] | None = None,
    reward_params: Mapping[str, Mapping[str, float]] | None = None,
) -> Task:
    """Angle tracking: commanded body roll and pitch (rad) and yaw rate (rad/s), standing in place."""
    return Task(
        name="angle",
        command_names=("roll", "pitch", "yaw_rate"),
        command_ranges=(tuple(roll), tuple(pitch), tuple(ang_vel_yaw)),
        terms=_terms(ANGLE_SCALES, reward_scales, reward_params or {}),
        resample_time_s=resample_time_s,
    )


def jump_task(
    height: Range = (0.27, 0.45),
    resample_time_s: float = 4.0,
    reward_scales: Mapping[str, float] | None = None,
    reward_params: Mapping[str, Mapping[str, float]] | None = None,
) -> Task:
    """Jumping: a commanded trunk height (m); the command's last two entries are 0."""
    return Task(
        name="jump",
        command_names=("height", "unused_1", "unused_2"),
        command_ranges=(tuple(height), (0.0, 0.0), (0.0, 0.0)),
        terms=_terms(JUMP_SCALES, reward_scales, reward_params or {}),
        resample_time_s=resample_time_s,
    )
