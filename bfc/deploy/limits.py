"""The robot's own hard joint limits, independent of any bundle: a bundle's barrier bounds may only narrow them.

For the Go1 the table is ``robots/go1/sdk_limits.yaml``: the Unitree legged SDK's ``go1_const.h`` limits, the
ones its ``Safety.PositionLimit`` clips to. It is read from the repository's ``robots`` directory, found the way
the rest of bfc finds ``robots/go1`` (relative to the package; bfc is installed editable), not from the bundle and
not from a copy inside the package, so there is one table. A bundle whose barrier bounds reach past the table is
refused before anything is sent (:func:`check_bundle_limits`); the safety monitor clips and trips on the
intersection of the two, so a joint no barrier term constrains still has the table's limits.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bfc.errors import BfcError

if TYPE_CHECKING:
    from bfc.deploy.manifest import Manifest

__all__ = ["HARD_LIMIT_TABLES", "LIMIT_TOLERANCE", "HardLimits", "check_bundle_limits", "hard_limits"]

ROBOTS_DIR = Path(__file__).resolve().parents[2] / "robots"
"""``robots/`` of the repository."""
HARD_LIMIT_TABLES = {"go1": ROBOTS_DIR / "go1" / "sdk_limits.yaml"}
"""The hard joint limit table of each robot a manifest may name."""
LIMIT_TOLERANCE = 1e-9
"""Bounds equal to the table's up to this (rad) count as inside (a spec that intersects with the table copies it)."""


@dataclass(frozen=True)
class HardLimits:
    """Hard joint position limits of a robot, in a given joint order."""

    joints: tuple[str, ...]
    lower: np.ndarray
    """Lower limits (rad). Shape: ``[len(joints)]``."""
    upper: np.ndarray
    """Upper limits (rad). Shape: ``[len(joints)]``."""
    source: Path
    """The table they came from."""


def hard_limits(robot: str, joints: Sequence[str], table: str | Path | None = None) -> HardLimits:
    """The robot's hard limits for ``joints``, read from its table.

    Args:
        robot: Robot name (``go1``).
        joints: Joint names, in the order wanted (the policy's).
        table: A limits table to read instead of the robot's own (tests).

    Raises:
        BfcError: No table for this robot, an unreadable table, or a joint the table lacks.
    """
    from bfc.robot.table import load_limits_table

    path = Path(table) if table is not None else HARD_LIMIT_TABLES.get(robot)
    if path is None:
        raise BfcError(
            f"no hard joint limit table for robot {robot!r}", fix=f"known robots: {sorted(HARD_LIMIT_TABLES)}"
        )
    if not path.is_file():
        raise BfcError(
            "the robot's hard joint limit table is missing",
            file=path,
            fix="run from a bfc checkout installed editable (`pip install -e .`), which has robots/go1",
        )
    by_name = {j.name: j for j in load_limits_table(path).joints}
    missing = [name for name in joints if name not in by_name]
    if missing:
        raise BfcError(
            f"the hard joint limit table has no entry for {missing}", file=path, field="joints", fix="add them"
        )
    lower = np.array([by_name[name].lower for name in joints], dtype=np.float64)
    upper = np.array([by_name[name].upper for name in joints], dtype=np.float64)
    return HardLimits(joints=tuple(joints), lower=lower, upper=upper, source=path)


def check_bundle_limits(manifest: Manifest, limits: HardLimits, source: str | Path | None = None) -> None:
    """Refuse a bundle whose barrier bounds, or default pose, reach past the robot's hard limits.

    Every barrier entry that names a joint must lie inside the table (up to :data:`LIMIT_TOLERANCE`): a bundle may
    narrow the robot's limits, never widen them. The default pose must lie strictly inside them.

    Args:
        manifest: The bundle's manifest.
        limits: The robot's hard limits, in ``manifest.joints`` order.
        source: The manifest file, for the message.

    Raises:
        BfcError: Listing every offending entry; its field is the first one.
    """
    where = {name: j for j, name in enumerate(limits.joints)}
    problems: list[tuple[str, str]] = []
    tol = LIMIT_TOLERANCE
    for i, term in enumerate(manifest.barrier.terms):
        for k, e in enumerate(term.entries):
            j = where.get(e.name)
            if j is not None and (e.lower < limits.lower[j] - tol or e.upper > limits.upper[j] + tol):
                problems.append(
                    (
                        f"barrier.terms.{i}.entries.{k}",
                        f"{e.name} [{e.lower:.4f}, {e.upper:.4f}] reaches past the robot's "
                        f"[{limits.lower[j]:.4f}, {limits.upper[j]:.4f}]",
                    )
                )
    for j, pose in enumerate(manifest.action.default_pose):
        if not limits.lower[j] < pose < limits.upper[j]:
            problems.append(
                (
                    f"action.default_pose.{j}",
                    f"{pose:.4f} for {limits.joints[j]} is not strictly inside the robot's "
                    f"[{limits.lower[j]:.4f}, {limits.upper[j]:.4f}]",
                )
            )
    if problems:
        raise BfcError(
            f"the bundle's joint bounds are wider than the robot's hard joint limits ({limits.source}): "
            + "; ".join(f"{f}: {m}" for f, m in problems),
            file=source,
            field=problems[0][0],
            fix="train with bounds inside the robot's limits (list robots/go1/sdk_limits.yaml among the spec's robot "
            "sources, as specs/go1/*.yaml do) and re-export",
        )
