"""Joint limits and robot descriptions: the nouns every robot loader returns.

A :class:`RobotDescription` is what bfc knows about a robot's movable joints, whatever file or env it came
from: hard limits (in SI units, radians or metres), velocity and effort limits where the source has them, a
nominal pose, and where each joint lives in ``qpos``/``qvel`` and in the observation.

Example:
    >>> knee = JointLimits("knee", "hinge", -2.818, -0.888, True, None, None, -1.5, 9, 8)
    >>> lo, hi = knee.soft_limits(0.9)
    >>> round(lo, 4), round(hi, 4)
    (-2.7215, -0.9845)
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from bfc.errors import BfcError

__all__ = ["ANGULAR_TYPES", "LINEAR_TYPES", "JointLimits", "RobotDescription"]

ANGULAR_TYPES = frozenset({"revolute", "continuous", "hinge"})
"""Joint types whose position is an angle in radians."""

LINEAR_TYPES = frozenset({"prismatic", "slide"})
"""Joint types whose position is a length in metres."""


@dataclass(frozen=True)
class JointLimits:
    """Limits and addresses of one movable joint.

    Attributes:
        name: Joint name as written in the source.
        type: ``"revolute"``, ``"prismatic"``, ``"continuous"`` (URDF) or ``"hinge"``, ``"slide"`` (MJCF).
        lower: Lower position limit in radians (angular) or metres (linear); ``None`` when unlimited.
        upper: Upper position limit, same units; ``None`` when unlimited.
        limited: Whether the joint has a position range.
        velocity: Velocity limit where the source has one (URDF ``<limit velocity>``), else ``None``.
        effort: Effort limit: URDF ``<limit effort>``; MJCF ``actuatorfrcrange`` or the driving actuator's
            force range (or ``ctrlrange * gear`` for a motor); else ``None``.
        nominal: Nominal position (URDF zero pose, MJCF ``qpos0`` or a keyframe, a gym env's ``init_qpos``).
        qpos_address: Index of the joint's position in ``qpos`` (URDF: order among movable joints).
        qvel_address: Index of the joint's velocity in ``qvel`` (URDF: order among movable joints).
        obs_index: Index of the joint's position in the env observation (gym envs only).
        obs_vel_index: Index of the joint's velocity in the env observation (gym envs only).
        raw_lower: Lower limit as written in the file (degrees when MJCF ``compiler angle="degree"``).
        raw_upper: Upper limit as written in the file.
        raw_unit: Unit of the raw values: ``"rad"``, ``"deg"`` or ``"m"``.
    """

    name: str
    type: str
    lower: float | None
    upper: float | None
    limited: bool
    velocity: float | None
    effort: float | None
    nominal: float
    qpos_address: int | None
    qvel_address: int | None
    obs_index: int | None = None
    obs_vel_index: int | None = None
    raw_lower: float | None = None
    raw_upper: float | None = None
    raw_unit: str = "rad"

    @property
    def is_angular(self) -> bool:
        """Whether the joint's position is an angle (radians)."""
        return self.type in ANGULAR_TYPES

    @property
    def unit(self) -> str:
        """SI unit of :attr:`lower`, :attr:`upper` and :attr:`nominal`: ``"rad"`` or ``"m"``."""
        return "m" if self.type in LINEAR_TYPES else "rad"

    def _hard_range(self) -> tuple[float, float]:
        if not self.limited or self.lower is None or self.upper is None:
            raise BfcError(
                f"joint '{self.name}' ({self.type}) has no position limits",
                fix="give explicit bounds for this joint or leave it out of the barrier",
            )
        return self.lower, self.upper

    def soft_limits(self, factor: float = 1.0, margin: float = 0.0) -> tuple[float, float]:
        """Soft limits centred on the midpoint of the hard range.

        The range is ``mid +/- factor * half_range``, then shrunk by ``margin`` on each side (a negative margin
        widens it). Scaling is around the midpoint, never around zero, so an asymmetric range such as a knee's
        ``(-2.818, -0.888)`` stays inside its hard limits for any ``factor <= 1``.

        Args:
            factor: Fraction of the half range to keep; must be positive.
            margin: Distance (radians or metres) taken off each side after scaling.

        Returns:
            ``(lower, upper)`` of the soft range.

        Raises:
            BfcError: If the joint is unlimited, ``factor`` is not positive and finite, or the result is empty.
        """
        lower, upper = self._hard_range()
        if not (math.isfinite(factor) and factor > 0):
            raise BfcError(
                f"soft factor {factor!r} for joint '{self.name}' must be a positive finite number",
                fix="use a factor in (0, 1] to shrink the range, or > 1 to widen it",
            )
        if not math.isfinite(margin):
            raise BfcError(f"soft margin {margin!r} for joint '{self.name}' must be finite", fix="use a finite margin")
        mid = 0.5 * (lower + upper)
        half = 0.5 * (upper - lower)
        lo = mid - factor * half + margin
        hi = mid + factor * half - margin
        if factor <= 1.0 and margin >= 0.0:
            # Mathematically inside the hard range; clamp away floating-point rounding.
            lo, hi = max(lo, lower), min(hi, upper)
        if not lo < hi:
            raise BfcError(
                f"soft limits of joint '{self.name}' are empty: hard range [{lower:.6g}, {upper:.6g}] with "
                f"factor {factor:g} and margin {margin:g} gives [{lo:.6g}, {hi:.6g}]",
                fix="use a larger soft factor or a smaller margin",
            )
        return lo, hi

    @property
    def nominal_inside(self) -> bool | None:
        """Whether the nominal position lies inside the hard limits (inclusive); ``None`` when unlimited."""
        if not self.limited or self.lower is None or self.upper is None:
            return None
        return self.lower <= self.nominal <= self.upper

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every field plus ``nominal_inside`` and ``unit``."""
        out = asdict(self)
        out["nominal_inside"] = self.nominal_inside
        out["unit"] = self.unit
        return out


@dataclass(frozen=True)
class RobotDescription:
    """The movable joints of one robot and where their limits came from.

    Attributes:
        source: The file path as given, or the gym env id.
        kind: ``"urdf"``, ``"mjcf"`` or ``"gym"``.
        joints: Movable joints in model order; fixed, free, ball, floating and planar joints are skipped.
        nominal_source: Where :attr:`JointLimits.nominal` came from, e.g. ``"URDF zero pose"``, ``"qpos0"``,
            ``"keyframe 'home'"``, ``"env init_qpos"``.
    """

    source: str
    kind: str
    joints: tuple[JointLimits, ...]
    nominal_source: str

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in model order."""
        return tuple(j.name for j in self.joints)

    @property
    def limited_joints(self) -> tuple[JointLimits, ...]:
        """The joints that have position limits (root slide/hinge joints of planar walkers do not)."""
        return tuple(j for j in self.joints if j.limited)

    def _listing(self) -> str:
        return ", ".join(self.names) if self.joints else "(none)"

    def joint(self, name: str) -> JointLimits:
        """The joint called ``name``.

        Raises:
            BfcError: If there is no movable joint of that name; the message lists the valid names.
        """
        for j in self.joints:
            if j.name == name:
                return j
        raise BfcError(
            f"robot has no movable joint '{name}'; its joints are: {self._listing()}",
            file=self.source,
            fix="use one of the listed joint names",
        )

    def select(self, patterns: str | Sequence[str]) -> tuple[JointLimits, ...]:
        """Joints matching names or ``fnmatch`` globs, in model order, without duplicates.

        Args:
            patterns: ``"all"`` for every joint, or one name/glob (``"*_thigh_joint"``), or a sequence of them.

        Returns:
            The matching joints in model order.

        Raises:
            BfcError: If a pattern matches no joint; the message names the pattern and lists the joints.
        """
        if isinstance(patterns, str):
            if patterns == "all":
                return self.joints
            patterns = [patterns]
        chosen: set[str] = set()
        for pattern in patterns:
            if pattern == "all":
                chosen.update(self.names)
                continue
            hits = [n for n in self.names if n == pattern or fnmatch.fnmatchcase(n, pattern)]
            if not hits:
                raise BfcError(
                    f"joint pattern '{pattern}' matches no movable joint; the joints are: {self._listing()}",
                    file=self.source,
                    fix="use 'all', a joint name or a glob such as '*_knee*'",
                )
            chosen.update(hits)
        return tuple(j for j in self.joints if j.name in chosen)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: source, kind, nominal_source and one dict per joint."""
        return {
            "source": self.source,
            "kind": self.kind,
            "nominal_source": self.nominal_source,
            "joints": [j.to_dict() for j in self.joints],
        }
