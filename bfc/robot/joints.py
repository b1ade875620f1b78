"""Joint limits and robot descriptions: the nouns every robot loader returns.

A :class:`RobotDescription` is what bfc knows about a robot's movable joints, whatever file or env it came
from: hard limits (in SI units, radians or metres), velocity and effort limits where the source has them, a
nominal pose, and where each joint lives in ``qpos``/``qvel`` and in the observation.

Example:
    >>> knee = JointLimits("knee", "hinge", -2.818, -0.888, True, None, None, -1.5, 9, 8)
    >>> lo, hi = knee.soft_limits(0.9)
    >>> round(lo, 4), round(hi, 4)
    (-2.7215, -0.9845)
    >>> nominal_position(-2.618, 0.0, 0.0)  # Walker2d's thigh: bfc compile refuses this nominal
    'on bound'
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, Literal

from bfc.errors import BfcError

__all__ = [
    "ANGULAR_TYPES",
    "LINEAR_TYPES",
    "NOMINAL_POSE_FIX",
    "JointLimits",
    "Mimic",
    "NominalPosition",
    "RobotDescription",
    "SkippedJoint",
    "nominal_position",
]

ANGULAR_TYPES = frozenset({"revolute", "continuous", "hinge"})
"""Joint types whose position is an angle in radians."""

LINEAR_TYPES = frozenset({"prismatic", "slide"})
"""Joint types whose position is a length in metres."""

NominalPosition = Literal["inside", "on bound", "outside"]
"""Where a nominal value lies relative to a ``[lower, upper]`` range (see :func:`nominal_position`)."""

NOMINAL_POSE_FIX = (
    "widen the bounds with a negative margin (bounds: {from: robot, margin: -0.05} moves each limit 0.05 rad or m "
    "outwards; soft_factor only narrows and must be in (0, 1]), give explicit bounds, leave those joints out, or set "
    "nominal_check: warn if the env really starts there"
)
"""The fix shown when a nominal pose lies on or outside the bounds (``bfc inspect bounds`` and ``bfc compile``)."""


def nominal_position(lower: float, upper: float, nominal: float) -> NominalPosition:
    """Where ``nominal`` lies in ``[lower, upper]``, by the rule ``bfc compile`` enforces.

    Inside means strictly inside, ``lower < nominal < upper``: a barrier whose bound passes through the
    nominal pose is at its edge in the robot's default state, so a nominal exactly on a bound is reported
    apart from one inside. There is no tolerance: the comparison is on the numbers as read.

    Args:
        lower: Lower bound (radians or metres).
        upper: Upper bound, same unit.
        nominal: Nominal value, same unit.

    Returns:
        ``"inside"``, ``"on bound"`` (equal to ``lower`` or ``upper``) or ``"outside"`` (also for NaN).

    Example:
        >>> [nominal_position(-1.0, 0.0, q) for q in (-0.5, 0.0, 0.5)]
        ['inside', 'on bound', 'outside']
    """
    if lower < nominal < upper:
        return "inside"
    if nominal in (lower, upper):
        return "on bound"
    return "outside"


@dataclass(frozen=True)
class Mimic:
    """A joint that follows another: ``q = multiplier * q_parent + offset`` (URDF ``<mimic>``).

    Attributes:
        joint: Name of the joint it follows (the parent).
        multiplier: Factor on the parent's position (URDF default 1).
        offset: Added after scaling, in the joint's unit (URDF default 0).
    """

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0

    def describe(self) -> str:
        """Short text such as ``"knee x-1.5 +0.1"`` (offset left out when 0)."""
        text = f"{self.joint} x{self.multiplier:g}"
        return text + (f" {self.offset:+g}" if self.offset else "")


@dataclass(frozen=True)
class SkippedJoint:
    """A joint of the source that has no single position to bound, so it is left out of the description.

    Attributes:
        name: Joint name as written in the source.
        type: Its type: ``"fixed"``, ``"floating"``, ``"planar"`` (URDF) or ``"free"``, ``"ball"`` (MJCF).
    """

    name: str
    type: str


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
        mimic: The joint this one follows, where the source says so (URDF ``<mimic>``, MJCF joint equality).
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
    mimic: Mimic | None = None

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
                fix="use a soft factor in (0, 1] to narrow the range about its midpoint; to widen it, use a "
                "negative margin",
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
        """Whether the nominal position lies inside the hard limits, bounds included; ``None`` when unlimited.

        Inclusive, so a nominal on a bound counts as inside here; :attr:`nominal_position` tells the two apart
        by the strict rule ``bfc compile`` applies.
        """
        if not self.limited or self.lower is None or self.upper is None:
            return None
        return self.lower <= self.nominal <= self.upper

    @property
    def nominal_position(self) -> NominalPosition | None:
        """:func:`nominal_position` of the nominal pose in the hard limits; ``None`` when unlimited."""
        if not self.limited or self.lower is None or self.upper is None:
            return None
        return nominal_position(self.lower, self.upper, self.nominal)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every field plus ``nominal_inside``, ``nominal_position`` and ``unit``.

        ``mimic`` is ``{"joint", "multiplier", "offset"}`` or ``None``.
        """
        out = asdict(self)
        out["nominal_inside"] = self.nominal_inside
        out["nominal_position"] = self.nominal_position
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
        skipped: The joints left out of :attr:`joints`, in source order, so that a listing can say so.
    """

    source: str
    kind: str
    joints: tuple[JointLimits, ...]
    nominal_source: str
    skipped: tuple[SkippedJoint, ...] = ()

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
        """JSON-ready dict: source, kind, nominal_source, one dict per joint and the skipped joints."""
        return {
            "source": self.source,
            "kind": self.kind,
            "nominal_source": self.nominal_source,
            "joints": [j.to_dict() for j in self.joints],
            "skipped": [asdict(s) for s in self.skipped],
        }
