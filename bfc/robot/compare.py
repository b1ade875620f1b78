"""Compare the joint limits of two robot descriptions (e.g. a Go1 URDF against its MJCF)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from bfc.errors import BfcError
from bfc.robot.joints import JointLimits, RobotDescription

__all__ = ["COMPARED_FIELDS", "TOLERANCE", "JointDiff", "check_tolerance", "compare_descriptions"]

COMPARED_FIELDS: tuple[str, ...] = ("lower", "upper", "velocity", "effort", "nominal")
"""Fields of :class:`JointLimits` that :func:`compare_descriptions` compares."""

TOLERANCE = 1e-4
"""Default tolerance: values closer than this (rad or m; the same number for velocity and effort) count as equal.

A limit written in degrees in one file and in radians in the other differs by rounding, around 1e-6 rad,
which is no difference worth reporting; 1e-4 rad is 0.006 degrees.
"""


@dataclass(frozen=True)
class JointDiff:
    """One joint's values in two descriptions.

    Attributes:
        name: Joint name.
        a: Values of :data:`COMPARED_FIELDS` in description a; ``None`` if the joint is missing there.
        b: Values in description b; ``None`` if the joint is missing there.
        differs: Names of the fields whose values differ by more than the tolerance (a value against ``None``
            differs); empty when the joint is missing on one side.
        deltas: ``b - a`` per field where both sides have a value (also the ones within the tolerance).
        tolerance: The tolerance ``differs`` was decided with.
    """

    name: str
    a: dict[str, float | None] | None
    b: dict[str, float | None] | None
    differs: frozenset[str]
    deltas: dict[str, float] = field(default_factory=dict)
    tolerance: float = TOLERANCE

    @property
    def missing(self) -> str | None:
        """``"missing in a"``, ``"missing in b"`` or ``None`` when the joint is in both."""
        if self.a is None:
            return "missing in a"
        if self.b is None:
            return "missing in b"
        return None

    @property
    def within_tolerance(self) -> frozenset[str]:
        """Fields whose values are not identical but differ by no more than the tolerance."""
        return frozenset(f for f, d in self.deltas.items() if d != 0.0 and f not in self.differs)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready row: name, both sides' values, ``b - a``, the differing fields and what is missing."""
        return {
            "name": self.name,
            "a": self.a,
            "b": self.b,
            "delta": self.deltas,
            "differs": sorted(self.differs),
            "tolerance": self.tolerance,
            "missing": self.missing,
        }

    @property
    def same(self) -> bool:
        """Whether the joint is in both descriptions with values equal within the tolerance."""
        return self.missing is None and not self.differs


def check_tolerance(tol: float) -> float:
    """``tol`` if it is a finite number >= 0.

    Raises:
        BfcError: Negative, NaN or infinite.
    """
    if not (math.isfinite(tol) and tol >= 0):
        raise BfcError(f"tolerance {tol!r} must be a finite number >= 0", field="--tol", fix="use e.g. --tol 1e-4")
    return tol


def _values(joint: JointLimits | None) -> dict[str, float | None] | None:
    return None if joint is None else {f: getattr(joint, f) for f in COMPARED_FIELDS}


def _differ(x: float | None, y: float | None, tol: float) -> bool:
    if x is None or y is None:
        return (x is None) != (y is None)
    return abs(x - y) > tol


def _deltas(va: dict[str, float | None], vb: dict[str, float | None]) -> dict[str, float]:
    return {f: vb[f] - va[f] for f in COMPARED_FIELDS if va[f] is not None and vb[f] is not None}


def compare_descriptions(a: RobotDescription, b: RobotDescription, tol: float = TOLERANCE) -> list[JointDiff]:
    """Per-joint differences between two descriptions.

    Args:
        a: First description; its joint order comes first.
        b: Second description; joints only in b follow in b's order.
        tol: Values whose difference is at most this are equal (radians or metres; velocity and effort are
            compared with the same number).

    Returns:
        One :class:`JointDiff` per joint name in the union.

    Raises:
        BfcError: ``tol`` is negative or not finite.
    """
    check_tolerance(tol)
    by_name_a = {j.name: j for j in a.joints}
    by_name_b = {j.name: j for j in b.joints}
    names = list(by_name_a) + [n for n in by_name_b if n not in by_name_a]
    rows: list[JointDiff] = []
    for name in names:
        va, vb = _values(by_name_a.get(name)), _values(by_name_b.get(name))
        differs: frozenset[str] = frozenset()
        deltas: dict[str, float] = {}
        if va is not None and vb is not None:
            differs = frozenset(f for f in COMPARED_FIELDS if _differ(va[f], vb[f], tol))
            deltas = _deltas(va, vb)
        rows.append(JointDiff(name=name, a=va, b=vb, differs=differs, deltas=deltas, tolerance=tol))
    return rows
