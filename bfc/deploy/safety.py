"""Runtime safety that does not depend on the policy behaving, built on the run's own compiled barrier.

The :class:`SafetyMonitor` rebuilds the barrier from the manifest (the same kernel, bounds, delta and gamma the
policy was shaped with; a kernel that would import code is refused) and reads the robot's hard joint limits
(``robots/go1/sdk_limits.yaml``, :mod:`bfc.deploy.limits`): a bundle whose bounds are wider is refused, and the
bounds it enforces are the intersection of the two (a joint no barrier term constrains keeps the table's limits).
Every control period it:

- **clips joint targets** into those bounds shrunk by ``clip_margin`` before they are sent (during the
  start-up ramp the bounds are widened to include the starting pose, so the ramp never jumps);
- **evaluates h** on the measured observation and counts a warning when a term's ``h`` drops below ``h_warn``;
- **trips** (latched; the loop then sends nothing but damping) when

  ==================== ====================================================================================
  reason               rule
  ==================== ====================================================================================
  ``nonfinite_state``  a measured q, qd, tau, quaternion, gyro, timestamp or backend extra (``tick``, the sim's
                       ground truth) is NaN or inf
  ``stale_state``      the state's timestamp (the robot's own ``tick`` on a Go1) has not advanced for more than
                       ``max_stale_periods`` periods: a silent robot and frozen sensors alike
  ``bad_quaternion``   the IMU quaternion's norm differs from 1 by more than ``quat_norm_tolerance`` (a zero
                       quaternion would read as level and hide any tilt)
  ``tilt``             ``|roll|`` or ``|pitch|`` from the IMU quaternion exceeds ``tilt_limit`` (1.6 rad, as
                       walk-these-ways)
  ``joint_limit``      a joint is outside its barrier bounds by more than ``trip_margin`` (at start-up, a joint
                       already outside may not move further out than it started, plus the margin)
  ``power``            estimated power ``sum_j |tau_j qd_j|`` exceeds ``power_limit_w``
  ``nonfinite_action`` the policy output contains NaN or inf (checked before it is used)
  ``watchdog``         the backend's command watchdog fired: the loop did not refresh the position command within
                       ``watchdog_periods`` periods (a stalled policy); the backend was already damping
  ``interrupted``      Ctrl-C (KeyboardInterrupt, SIGINT) during the loop
  ``signal``           SIGTERM or SIGHUP (a ``kill``, a closed ssh session) during the loop
  ``error``            an exception in the backend or the policy
  ==================== ====================================================================================

Each trip carries its reason (:class:`TripReason`) and a sentence saying what was measured.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from bfc.deploy.backends.base import RobotState
from bfc.deploy.limits import HardLimits, check_bundle_limits, hard_limits
from bfc.deploy.manifest import Manifest
from bfc.deploy.observation import roll_pitch
from bfc.errors import BfcError

__all__ = ["SafetyConfig", "SafetyMonitor", "Trip", "TripReason"]


class TripReason(enum.StrEnum):
    """Why the loop went to damping."""

    NONFINITE_STATE = "nonfinite_state"
    STALE_STATE = "stale_state"
    TILT = "tilt"
    JOINT_LIMIT = "joint_limit"
    POWER = "power"
    NONFINITE_ACTION = "nonfinite_action"
    BAD_QUATERNION = "bad_quaternion"
    WATCHDOG = "watchdog"
    INTERRUPTED = "interrupted"
    SIGNAL = "signal"
    ERROR = "error"


@dataclass(frozen=True)
class Trip:
    """One safety trip."""

    reason: TripReason
    message: str
    step: int
    """Control step at which it tripped."""

    def __str__(self) -> str:
        return f"{self.reason.value} at step {self.step}: {self.message}"


@dataclass(frozen=True)
class SafetyConfig:
    """Limits of the safety monitor (defaults suit a Go1)."""

    clip_margin: float = 0.02
    """Targets are clipped to ``[lower + margin, upper - margin]`` of the barrier bounds (rad)."""
    trip_margin: float = 0.1
    """Trip when a measured joint is outside its bounds by more than this (rad)."""
    tilt_limit: float = 1.6
    """Trip when ``|roll|`` or ``|pitch|`` exceeds this (rad)."""
    max_stale_periods: int = 5
    """Trip when the state timestamp has not advanced for more than this many consecutive periods."""
    quat_norm_tolerance: float = 0.1
    """Trip when ``| |quat| - 1 |`` exceeds this (an IMU reports unit quaternions; 0.1 leaves room for noise)."""
    watchdog_periods: int = 5
    """The backend damps when the loop has not refreshed the position command for this many control periods."""
    power_limit_w: float = 1500.0
    """Trip when ``sum_j |tau_j qd_j|`` exceeds this (W)."""
    h_warn: float = 0.0
    """Warn when a barrier term's ``h`` falls below this."""

    def __post_init__(self) -> None:
        if self.watchdog_periods < 1 or self.max_stale_periods < 0 or not self.quat_norm_tolerance > 0:
            raise BfcError(
                f"safety limits out of range: watchdog_periods {self.watchdog_periods} (at least 1), max_stale_periods "
                f"{self.max_stale_periods} (at least 0), quat_norm_tolerance {self.quat_norm_tolerance} (positive)",
                fix="pass sensible SafetyConfig values",
            )


@dataclass
class SafetyMonitor:
    """Checks states and actions against a bundle's barrier and limits; latches the first trip.

    Args:
        manifest: The bundle's manifest (barrier, joint order).
        config: Limits.
        hard: The robot's hard joint limits (default: its table, :func:`bfc.deploy.limits.hard_limits`).

    Raises:
        BfcError: A kernel that cannot be resolved, or bounds wider than the robot's hard limits.
    """

    manifest: Manifest
    config: SafetyConfig = field(default_factory=SafetyConfig)
    hard: HardLimits | None = None

    def __post_init__(self) -> None:
        self.barrier = self.manifest.barrier.compile(check_nan=False)
        """The run's compiled barrier, rebuilt from the manifest."""
        self.joints = tuple(self.manifest.joints)
        if self.hard is None:
            self.hard = hard_limits(self.manifest.robot, self.joints)
        check_bundle_limits(self.manifest, self.hard)
        lower, upper = self.manifest.barrier.joint_bounds(self.joints)
        self.lower = np.maximum(lower, self.hard.lower)
        """Per-joint bounds (rad), policy joint order: the barrier's, within the robot's hard limits. ``[12]``."""
        self.upper = np.minimum(upper, self.hard.upper)
        self.tripped: Trip | None = None
        self.warnings = 0
        """Periods with a barrier term's ``h`` below ``h_warn``."""
        self.first_warning: str | None = None
        self.last_h = math.nan
        self.last_excess = 0.0
        self.last_power = 0.0
        self.last_roll_pitch = (0.0, 0.0)
        self._allow = np.full(len(self.joints), self.config.trip_margin)
        self._last_timestamp: float | None = None
        self._stale = 0
        self.barrier(np.zeros((1, self.manifest.obs.size)))  # warm-up: the first call builds the constants

    # -- start-up -----------------------------------------------------------------------------------------
    def arm(self, state: RobotState) -> None:
        """Record the starting state: a joint that starts outside its bounds may not go further out."""
        q = np.asarray(state.q, dtype=np.float64)
        excess = np.maximum(np.maximum(q - self.upper, self.lower - q), 0.0)
        self._allow = np.where(np.isfinite(excess), excess, 0.0) + self.config.trip_margin
        self._last_timestamp = None
        self._stale = 0

    # -- checks -------------------------------------------------------------------------------------------
    def check_state(self, state: RobotState, obs: np.ndarray, step: int, warn: bool = True) -> Trip | None:
        """Check one measured state (and its observation, for ``h``).

        Args:
            state: Measured state, policy joint order.
            obs: The observation built from it. Shape: ``[obs]``.
            step: Control step (for the trip record).
            warn: Count an ``h`` below ``h_warn`` as a warning (the loop turns this off during the ramp, which
                may start outside the bounds).

        Returns:
            The trip, if this state trips the monitor (latched), else ``None``.
        """
        if self.tripped is not None:
            return self.tripped
        cfg = self.config
        bad = self._nonfinite(state)
        if bad is not None:
            return self.trip(TripReason.NONFINITE_STATE, bad, step)

        if self._last_timestamp is not None and state.timestamp <= self._last_timestamp:
            self._stale += 1
            if self._stale > cfg.max_stale_periods:
                return self.trip(
                    TripReason.STALE_STATE,
                    f"state timestamp stuck at {state.timestamp:.4f} s for {self._stale} periods "
                    f"(limit {cfg.max_stale_periods})",
                    step,
                )
        else:
            self._stale = 0
            self._last_timestamp = state.timestamp

        quat = np.asarray(state.quat, dtype=np.float64)
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > cfg.quat_norm_tolerance:  # before tilt: roll/pitch of a zero quaternion are NaN
            return self.trip(
                TripReason.BAD_QUATERNION,
                f"IMU quaternion {np.round(quat, 4).tolist()} has norm {norm:.4f}, not 1 "
                f"(tolerance {cfg.quat_norm_tolerance})",
                step,
            )
        roll, pitch = roll_pitch(quat / norm)
        self.last_roll_pitch = (roll, pitch)
        if abs(roll) > cfg.tilt_limit or abs(pitch) > cfg.tilt_limit:
            return self.trip(
                TripReason.TILT,
                f"|roll| {abs(roll):.3f} or |pitch| {abs(pitch):.3f} rad exceeds {cfg.tilt_limit} rad",
                step,
            )

        q = np.asarray(state.q, dtype=np.float64)
        excess = np.maximum(np.maximum(q - self.upper, self.lower - q), 0.0)
        self.last_excess = float(excess.max()) if excess.size else 0.0
        self._allow = np.minimum(self._allow, np.maximum(excess, 0.0) + cfg.trip_margin)  # came back: tighten
        over = excess > self._allow
        if over.any():
            j = int(np.argmax(np.where(over, excess - self._allow, -np.inf)))
            return self.trip(
                TripReason.JOINT_LIMIT,
                f"{self.joints[j]} at {q[j]:.3f} rad is {excess[j]:.3f} rad outside its barrier bounds "
                f"[{self.lower[j]:.3f}, {self.upper[j]:.3f}] (allowed {self._allow[j]:.3f})",
                step,
            )

        power = float(np.sum(np.abs(np.asarray(state.tau_est) * np.asarray(state.qd))))
        self.last_power = power
        if power > cfg.power_limit_w:
            return self.trip(TripReason.POWER, f"estimated power {power:.0f} W exceeds {cfg.power_limit_w:.0f} W", step)

        out = self.barrier(np.asarray(obs, dtype=np.float64)[None, :])
        self.last_h = float(out.h_total[0])
        low = [name for name, h in out.h.items() if float(h[0]) < cfg.h_warn]
        if low and warn:
            self.warnings += 1
            if self.first_warning is None:
                self.first_warning = f"step {step}: barrier h below {cfg.h_warn} in {low} (h = {self.last_h:.3f})"
        return None

    def _nonfinite(self, state: RobotState) -> str | None:
        """What in ``state`` is NaN or inf (``None``: all finite), arrays, timestamp and extras alike."""
        arrays = {"q": state.q, "qd": state.qd, "tau_est": state.tau_est, "quat": state.quat, "gyro": state.gyro}
        for name, value in arrays.items():
            bad = ~np.isfinite(np.asarray(value, dtype=np.float64))
            if bad.any():
                return f"non-finite {name} in {self._names(name, np.flatnonzero(bad))}"
        if not math.isfinite(state.timestamp):
            return "non-finite state timestamp"
        extra = [key for key, value in state.extra.items() if not math.isfinite(float(value))]
        if extra:
            return f"non-finite backend reading {', '.join(extra)}"
        return None

    def check_action(self, action: np.ndarray, step: int) -> Trip | None:
        """Trip on a non-finite policy output ``[12]`` (before it is used)."""
        if self.tripped is not None:
            return self.tripped
        bad = ~np.isfinite(np.asarray(action, dtype=np.float64))
        if bad.any():
            return self.trip(
                TripReason.NONFINITE_ACTION,
                f"policy output non-finite in {self._names('action', np.flatnonzero(bad))}",
                step,
            )
        return None

    def trip(self, reason: TripReason, message: str, step: int) -> Trip:
        """Latch a trip (the first one wins) and return the latched trip."""
        if self.tripped is None:
            self.tripped = Trip(reason=reason, message=message, step=step)
        return self.tripped

    # -- targets ------------------------------------------------------------------------------------------
    def clip_targets(self, targets: np.ndarray, include: np.ndarray | None = None) -> np.ndarray:
        """Clip joint targets ``[12]`` into the barrier bounds shrunk by ``clip_margin``.

        Args:
            targets: Joint targets (rad), policy joint order. Shape: ``[12]``.
            include: A pose the clip range is widened to include (the ramp's starting pose). Shape: ``[12]``.

        Returns:
            The clipped targets. Shape: ``[12]``.
        """
        m = self.config.clip_margin
        lo = np.minimum(self.lower + m, self.upper)
        hi = np.maximum(self.upper - m, lo)
        if include is not None:
            lo = np.minimum(lo, include)
            hi = np.maximum(hi, include)
        return np.clip(np.asarray(targets, dtype=np.float64), lo, hi)

    def _names(self, what: str, idx: np.ndarray) -> str:
        if what in {"q", "qd", "tau_est", "action"} and len(self.joints) and idx.size:
            return ", ".join(self.joints[i] if i < len(self.joints) else f"{what}[{i}]" for i in idx)
        return ", ".join(f"{what}[{i}]" for i in idx)
