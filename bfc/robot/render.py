"""Tables and JSON for robot descriptions (``bfc bounds``-style output)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from bfc.robot.compare import COMPARED_FIELDS, TOLERANCE, JointDiff, compare_descriptions
from bfc.robot.joints import NOMINAL_POSE_FIX, NominalPosition, RobotDescription

if TYPE_CHECKING:
    from rich.table import Table
    from rich.text import Text

__all__ = [
    "bounds_notes",
    "descriptions_to_json",
    "format_delta",
    "format_value",
    "render_bounds_table",
    "render_comparison_table",
]

_DIFF_STYLE = "bold red"
_ON_BOUND_STYLE = "bold yellow"
_SMALL_STYLE = "dim"


def format_value(value: float | int | None, decimals: int = 4) -> str:
    """A number with ``decimals`` decimals (integers as they are), or ``"-"`` for ``None``."""
    if value is None:
        return "-"
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return f"{value:.{decimals}f}"


def format_delta(delta: float) -> str:
    """A difference ``b - a`` with its sign: 4 decimals from 1e-3 up, else in scientific notation.

    >>> format_delta(0.06), format_delta(-2e-6), format_delta(0.0)
    ('+0.0600', '-2.0e-06', '+0')
    """
    if delta == 0.0:
        return "+0"
    return f"{delta:+.4f}" if abs(delta) >= 1e-3 else f"{delta:+.1e}"


def _inside_cell(position: NominalPosition | None) -> Text:
    from rich.text import Text

    if position is None:
        return Text("-", style="dim")
    if position == "on bound":
        return Text("on bound", style=_ON_BOUND_STYLE)
    return Text("✓", style="green") if position == "inside" else Text("✗", style=_DIFF_STYLE)


def _names(names: list[str]) -> str:
    return f"{len(names)} joint(s): {', '.join(names)}"


def bounds_notes(desc: RobotDescription) -> list[str]:
    """The lines under a bounds table: units and nominal source, nominal on/outside a bound, skipped joints.

    Args:
        desc: The description.

    Returns:
        One line per note, in that order; the nominal-pose hint follows when any nominal is on or outside a
        bound (the rule is :func:`~bfc.robot.joints.nominal_position`, the one ``bfc compile`` applies).
    """
    outside = [j.name for j in desc.joints if j.nominal_position == "outside"]
    on_bound = [j.name for j in desc.joints if j.nominal_position == "on bound"]
    lines = [f"nominal pose: {desc.nominal_source}; angles in rad, lengths in m"]
    if outside:
        lines.append(f"nominal OUTSIDE the limits for {_names(outside)}")
    if on_bound:
        lines.append(f"nominal ON A BOUND for {_names(on_bound)}")
    if outside or on_bound:
        lines.append(
            f"bfc compile needs lower < nominal < upper for bounds from this robot; to fix: {NOMINAL_POSE_FIX}"
        )
    if desc.skipped:
        listing = ", ".join(f"{s.name} ({s.type})" for s in desc.skipped)
        lines.append(f"skipped, no single position to bound: {listing}")
    return lines


def render_bounds_table(desc: RobotDescription) -> Table:
    """A table of one description's joints: limits in radians/metres, nominal pose and addresses.

    Args:
        desc: The description.

    Returns:
        A ``rich`` table with columns joint, type, lower, upper, velocity, effort, nominal, inside, qpos, qvel,
        obs, obs_vel, and ``mimics`` (``parent xmultiplier +offset``) when a joint follows another. ``inside``
        is ✓ (strictly inside), ``on bound``, ✗ (outside) or ``-`` (unlimited). The caption holds
        :func:`bounds_notes`.
    """
    from rich.table import Table

    table = Table(title=f"{desc.kind}: {desc.source}")
    table.add_column("joint", style="bold")
    table.add_column("type")
    for column in ("lower", "upper", "velocity", "effort", "nominal"):
        table.add_column(column, justify="right")
    table.add_column("inside", justify="center")
    for column in ("qpos", "qvel", "obs", "obs_vel"):
        table.add_column(column, justify="right")
    with_mimic = any(j.mimic is not None for j in desc.joints)
    if with_mimic:  # only then: most robots have none, and the table is wide already
        table.add_column("mimics")
    for j in desc.joints:
        cells = [
            j.name,
            j.type,
            format_value(j.lower),
            format_value(j.upper),
            format_value(j.velocity),
            format_value(j.effort),
            format_value(j.nominal),
            _inside_cell(j.nominal_position),
            format_value(j.qpos_address),
            format_value(j.qvel_address),
            format_value(j.obs_index),
            format_value(j.obs_vel_index),
        ]
        if with_mimic:
            cells.append(j.mimic.describe() if j.mimic is not None else "-")
        table.add_row(*cells)
    table.caption = "\n".join(bounds_notes(desc))
    return table


def _side_cell(row: JointDiff, field: str, value: float | None, is_b: bool) -> Text | str:
    """One value of a comparison row: marked ``≠`` beyond the tolerance; b's cell shows ``Δ = b - a`` below it.

    The delta goes on a second line of the cell: beside the value, ten columns of it would not fit 160
    characters.
    """
    from rich.text import Text

    delta = row.deltas.get(field)
    text = format_value(value) + (" ≠" if field in row.differs else "")
    if is_b and delta is not None and delta != 0.0:
        text += f"\nΔ {format_delta(delta)}"
    if field in row.differs:
        return Text(text, style=_DIFF_STYLE)
    if field in row.within_tolerance:
        return Text(text, style=_SMALL_STYLE)
    return text


def render_comparison_table(a: RobotDescription, b: RobotDescription, tol: float = TOLERANCE) -> Table:
    """Side-by-side limits of two descriptions; cells differing by more than ``tol`` are bold red and marked ``≠``.

    Args:
        a: First description (its joint order comes first).
        b: Second description.
        tol: Tolerance of :func:`~bfc.robot.compare.compare_descriptions` (rad or m).

    Returns:
        A ``rich`` table with columns joint, then ``<field> a`` / ``<field> b`` for lower, upper, velocity,
        effort and nominal; a b cell whose value is not identical to a's shows ``(Δ b - a)``, dim when within
        ``tol``. Its caption names both sources, counts the differences beyond ``tol`` and the smaller ones.
    """
    from rich.table import Table
    from rich.text import Text

    rows = compare_descriptions(a, b, tol)
    table = Table(title="joint limits: a vs b")
    table.add_column("joint", style="bold")
    for field in COMPARED_FIELDS:
        table.add_column(f"{field} a", justify="right")
        table.add_column(f"{field} b", justify="right")
    for row in rows:
        cells: list[Text | str] = [row.name]
        for field in COMPARED_FIELDS:
            for side, is_b in ((row.a, False), (row.b, True)):
                if side is None:
                    cells.append(Text(row.missing or "", style="dim italic"))
                else:
                    cells.append(_side_cell(row, field, side[field], is_b))
        table.add_row(*cells)
    n_values = sum(len(r.differs) for r in rows)
    n_joints = sum(1 for r in rows if r.differs)
    n_missing = sum(1 for r in rows if r.missing is not None)
    n_small = sum(len(r.within_tolerance) for r in rows)
    table.caption = (
        f"a = {a.kind} {a.source}, b = {b.kind} {b.source}; "
        f"{n_values} value(s) differ in {n_joints} joint(s); {n_missing} joint(s) missing on one side\n"
        f"tolerance {tol:g} (rad or m; the same number for velocity and effort): {n_small} smaller "
        "difference(s) shown as Δ, not counted"
    )
    return table


def descriptions_to_json(desc: RobotDescription) -> list[dict[str, Any]]:
    """One JSON-ready object per joint, with every :class:`~bfc.robot.joints.JointLimits` field.

    Args:
        desc: The description.

    Returns:
        A list of dicts with keys name, type, lower, upper, limited, velocity, effort, nominal, qpos_address,
        qvel_address, obs_index, obs_vel_index, raw_lower, raw_upper, raw_unit, mimic, nominal_inside,
        nominal_position, unit. Skipped joints are not listed (see :attr:`RobotDescription.skipped`).
    """
    return [j.to_dict() for j in desc.joints]
