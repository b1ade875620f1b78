"""Runtime safety that does not depend on the policy behaving, built on the run's own compiled barrier.

The :class:`SafetyMonitor` rebuilds the barrier from the manifest (the same kernel, bounds, delta and gamma the
policy was shaped with) and, every control period:

- **clips joint targets** into the barrier bounds shrunk by ``clip_margin`` before they are sent (during the
  start-up ramp the bounds are widened to include the starting pose, so the ramp never jumps);
- **evaluates h** on the measured observation and counts a warning when a term's ``h`` drops below ``h_warn``;
- **trips** (latched; the loop then sends nothing but damping) when

  ==================== ====================================================================================
  reason               rule
  ==================== ====================================================================================
  ``nonfinite_state``  a measured q, qd, tau, quaternion or gyro entry is NaN or inf
  ``stale_state``      the state's timestamp has not advanced for more than ``max_stale_periods`` periods
  ``tilt``             ``|roll|`` or ``|pitch|`` from the IMU quaternion exceeds ``tilt_limit`` (1.6 rad, as
                       walk-these-ways)
  ``joint_limit``      a joint is outside its barrier bounds by more than ``trip_margin`` (at start-up, a joint
                       already outside may not move further out than it started, plus the margin)
  ``power``            estimated power ``sum_j |tau_j qd_j|`` exceeds ``power_limit_w``
  ``nonfinite_action`` the policy output contains NaN or inf (checked before it is used)
  ``interrupted``      Ctrl-C (KeyboardInterrupt) during the loop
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
from bfc.deploy.manifest import Manifest
from bfc.deploy.observation import roll_pitch

__all__ = ["SafetyConfig", "SafetyMonitor", "Trip", "TripReason"]


class TripReason(enum.StrEnum):
    """Why the loop went to damping."""

    NONFINITE_STATE = "nonfinite_state"
    STALE_STATE = "stale_state"
    TILT = "tilt"
    JOINT_LIMIT = "joint_limit"
    POWER = "power"
    NONFINITE_ACTION = "nonfinite_action"
    INTERRUPTED = "interrupted"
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
    power_limit_w: float = 1500.0
    """Trip when ``sum_j |tau_j qd_j|`` exceeds this (W)."""
    h_warn: float = 0.0
    """Warn when a barrier term's ``h`` falls below this."""


@dataclass
class SafetyMonitor:
    """Checks states and actions against a bundle's barrier and limits; latches the first trip.

    Args:
        manifest: The bundle's manifest (barrier, joint order).
        config: Limits.
    """

    manifest: Manifest
    config: SafetyConfig = field(default_factory=SafetyConfig)

    def __post_init__(self) -> None:
        self.barrier = self.manifest.barrier.compile(check_nan=False)
        """The run's compiled barrier, rebuilt from the manifest."""
        self.joints = tuple(self.manifest.joints)
        self.lower, self.upper = self.manifest.barrier.joint_bounds(self.joints)
        """Per-joint bounds (rad), policy joint order; ``+-inf`` where no term constrains a joint. ``[12]``."""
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
        arrays = {"q": state.q, "qd": state.qd, "tau_est": state.tau_est, "quat": state.quat, "gyro": state.gyro}
        for name, value in arrays.items():
            bad = ~np.isfinite(np.asarray(value, dtype=np.float64))
            if bad.any():
                where = self._names(name, np.flatnonzero(bad))
                return self.trip(TripReason.NONFINITE_STATE, f"non-finite {name} in {where}", step)
        if not math.isfinite(state.timestamp):
            return self.trip(TripReason.NONFINITE_STATE, "non-finite state timestamp", step)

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

        roll, pitch = roll_pitch(np.asarray(state.quat, dtype=np.float64) / np.linalg.norm(state.quat))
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
