"""What every deploy backend provides: robot state in, joint commands out, in the policy's joint order.

A backend is constructed from a bundle's :class:`~bfc.deploy.manifest.Manifest` and remaps between the policy's
joint order and its own motor order with ``manifest.motor_index`` (policy joint ``j`` is motor
``motor_index[j]``). Its :attr:`Backend.robot` describes the robot in the robot's own motor order, which the
loop checks against the manifest before :meth:`Backend.start` (nothing is sent before that check).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Backend", "Command", "RobotDescription", "RobotState", "go1_description", "remap_from", "remap_to"]


@dataclass(frozen=True)
class RobotDescription:
    """The robot a backend drives, as the manifest check sees it."""

    name: str
    """Robot name (``go1``)."""
    joint_names: tuple[str, ...]
    """Joint name of each motor, in the robot's motor order."""
    obs_dim: int | None = None
    """Observation size the deploy side builds for this robot (``None``: not checked)."""


def go1_description() -> RobotDescription:
    """The Go1 as the Unitree SDK numbers its motors: FR, FL, RR, RL x (hip, thigh, calf); 45 observations."""
    from bfc.deploy.manifest import SDK_MOTOR_ORDER

    return RobotDescription(name="go1", joint_names=SDK_MOTOR_ORDER, obs_dim=45)


@dataclass(frozen=True)
class RobotState:
    """One measured robot state, policy joint order.

    Attributes:
        q: Joint positions (rad). Shape: ``[12]``.
        qd: Joint velocities (rad/s). Shape: ``[12]``.
        tau_est: Estimated joint torques (N m). Shape: ``[12]``.
        quat: IMU orientation, body to world, ``(w, x, y, z)``. Shape: ``[4]``.
        gyro: IMU angular velocity, body frame (rad/s). Shape: ``[3]``.
        timestamp: When the state was measured (s; the backend's clock). A state whose timestamp does not
            advance is stale.
        extra: Backend-specific values to log (the sim's ground truth base height and velocity).
    """

    q: np.ndarray
    qd: np.ndarray
    tau_est: np.ndarray
    quat: np.ndarray
    gyro: np.ndarray
    timestamp: float
    extra: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Command:
    """One command a backend was given (the replay backend records these)."""

    kind: str
    """``position`` (PD to targets) or ``damp`` (zero stiffness, damping only)."""
    targets: np.ndarray | None
    """Joint targets (rad), policy joint order; ``None`` for ``damp``. Shape: ``[12]``."""
    kp: np.ndarray | None
    """Stiffness per joint; ``None`` for ``damp``. Shape: ``[12]``."""
    kd: np.ndarray | None
    """Damping per joint. Shape: ``[12]``."""


@runtime_checkable
class Backend(Protocol):
    """A robot, simulated, recorded or real."""

    robot: RobotDescription
    """The robot, in its own motor order."""
    runs_itself: bool
    """Its world advances on its own clock (a real robot, a threaded simulator): the loop must run in real
    time. ``False``: the loop calls :meth:`advance` once per period."""

    def start(self) -> None:
        """Connect / start the world; on return :meth:`read_state` has a state. Sends no motion command."""
        ...

    def read_state(self) -> RobotState:
        """The latest measured state (policy joint order)."""
        ...

    def send(self, targets: np.ndarray, kp: np.ndarray, kd: np.ndarray) -> None:
        """Hold joint targets with PD gains until the next command. Each argument ``[12]``, policy order."""
        ...

    def damp(self) -> None:
        """Damping mode: zero stiffness, damping only, zero feed-forward torque."""
        ...

    def advance(self, dt: float) -> None:
        """Step the world by ``dt`` seconds (only called when ``runs_itself`` is false)."""
        ...

    def stop(self) -> None:
        """Disconnect / stop the world (after damping)."""
        ...


def remap_to(policy_values: np.ndarray, motor_index: tuple[int, ...] | np.ndarray) -> np.ndarray:
    """Policy order -> motor order: ``out[motor_index[j]] = policy_values[j]``.

    Example:
        >>> remap_to(np.array([10.0, 11.0, 12.0]), (2, 0, 1))
        array([11., 12., 10.])
    """
    out = np.empty_like(np.asarray(policy_values))
    out[np.asarray(motor_index)] = policy_values
    return out


def remap_from(motor_values: np.ndarray, motor_index: tuple[int, ...] | np.ndarray) -> np.ndarray:
    """Motor order -> policy order: ``out[j] = motor_values[motor_index[j]]``.

    Example:
        >>> remap_from(np.array([11.0, 12.0, 10.0]), (2, 0, 1))
        array([10., 11., 12.])
    """
    return np.asarray(motor_values)[np.asarray(motor_index)]
