"""Compare the joint limits of two robot descriptions (e.g. a Go1 URDF against its MJCF)."""

from __future__ import annotations

from dataclasses import dataclass

from bfc.robot.joints import JointLimits, RobotDescription

__all__ = ["COMPARED_FIELDS", "TOLERANCE", "JointDiff", "compare_descriptions"]

COMPARED_FIELDS: tuple[str, ...] = ("lower", "upper", "velocity", "effort", "nominal")
"""Fields of :class:`JointLimits` that :func:`compare_descriptions` compares."""

TOLERANCE = 1e-6
"""Values closer than this are equal."""


@dataclass(frozen=True)
class JointDiff:
    """One joint's values in two descriptions.

    Attributes:
        name: Joint name.
        a: Values of :data:`COMPARED_FIELDS` in description a; ``None`` if the joint is missing there.
        b: Values in description b; ``None`` if the joint is missing there.
        differs: Names of the fields whose values differ by more than :data:`TOLERANCE` (a value against
            ``None`` differs); empty when the joint is missing on one side.
    """

    name: str
    a: dict[str, float | None] | None
    b: dict[str, float | None] | None
    differs: frozenset[str]

    @property
    def missing(self) -> str | None:
        """``"missing in a"``, ``"missing in b"`` or ``None`` when the joint is in both."""
        if self.a is None:
            return "missing in a"
        if self.b is None:
            return "missing in b"
        return None

    def to_dict(self) -> dict[str, object]:
        """JSON-ready row: name, both sides' values, the differing fields and what is missing."""
        return {"name": self.name, "a": self.a, "b": self.b, "differs": sorted(self.differs), "missing": self.missing}

    @property
    def same(self) -> bool:
        """Whether the joint is in both descriptions with equal values."""
        return self.missing is None and not self.differs


def _values(joint: JointLimits | None) -> dict[str, float | None] | None:
    return None if joint is None else {f: getattr(joint, f) for f in COMPARED_FIELDS}


def _differ(x: float | None, y: float | None) -> bool:
    if x is None or y is None:
        return (x is None) != (y is None)
    return abs(x - y) > TOLERANCE


def compare_descriptions(a: RobotDescription, b: RobotDescription) -> list[JointDiff]:
    """Per-joint differences between two descriptions.

    Args:
        a: First description; its joint order comes first.
        b: Second description; joints only in b follow in b's order.

    Returns:
        One :class:`JointDiff` per joint name in the union.
    """
    by_name_a = {j.name: j for j in a.joints}
    by_name_b = {j.name: j for j in b.joints}
    names = list(by_name_a) + [n for n in by_name_b if n not in by_name_a]
    rows: list[JointDiff] = []
    for name in names:
        va, vb = _values(by_name_a.get(name)), _values(by_name_b.get(name))
        differs: frozenset[str] = frozenset()
        if va is not None and vb is not None:
            differs = frozenset(f for f in COMPARED_FIELDS if _differ(va[f], vb[f]))
        rows.append(JointDiff(name=name, a=va, b=vb, differs=differs))
    return rows
