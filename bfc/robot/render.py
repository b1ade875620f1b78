"""Tables and JSON for robot descriptions (``bfc bounds``-style output)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from bfc.robot.compare import COMPARED_FIELDS, compare_descriptions
from bfc.robot.joints import RobotDescription

if TYPE_CHECKING:
    from rich.table import Table
    from rich.text import Text

__all__ = ["descriptions_to_json", "format_value", "render_bounds_table", "render_comparison_table"]

_DIFF_STYLE = "bold red"


def format_value(value: float | int | None, decimals: int = 4) -> str:
    """A number with ``decimals`` decimals (integers as they are), or ``"-"`` for ``None``."""
    if value is None:
        return "-"
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return f"{value:.{decimals}f}"


def _inside_cell(inside: bool | None) -> Text:
    from rich.text import Text

    if inside is None:
        return Text("-", style="dim")
    return Text("✓", style="green") if inside else Text("✗", style=_DIFF_STYLE)


def render_bounds_table(desc: RobotDescription) -> Table:
    """A table of one description's joints: limits in radians/metres, nominal pose and addresses.

    Args:
        desc: The description.

    Returns:
        A ``rich`` table with columns joint, type, lower, upper, velocity, effort, nominal, inside, qpos, qvel,
        obs, obs_vel. ``inside`` is ✓/✗ for whether the nominal pose is within the limits, ``-`` if unlimited.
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
    outside = []
    for j in desc.joints:
        if j.nominal_inside is False:
            outside.append(j.name)
        table.add_row(
            j.name,
            j.type,
            format_value(j.lower),
            format_value(j.upper),
            format_value(j.velocity),
            format_value(j.effort),
            format_value(j.nominal),
            _inside_cell(j.nominal_inside),
            format_value(j.qpos_address),
            format_value(j.qvel_address),
            format_value(j.obs_index),
            format_value(j.obs_vel_index),
        )
    caption = f"nominal pose: {desc.nominal_source}; angles in rad, lengths in m"
    if outside:
        caption += f"; nominal OUTSIDE the limits for {len(outside)} joint(s): {', '.join(outside)}"
    table.caption = caption
    return table


def render_comparison_table(a: RobotDescription, b: RobotDescription) -> Table:
    """Side-by-side limits of two descriptions; differing cells are bold red and marked ``≠``.

    Args:
        a: First description (its joint order comes first).
        b: Second description.

    Returns:
        A ``rich`` table with columns joint, then ``<field> a`` / ``<field> b`` for lower, upper, velocity,
        effort and nominal; its caption names both sources and counts the differences.
    """
    from rich.table import Table
    from rich.text import Text

    rows = compare_descriptions(a, b)
    table = Table(title="joint limits: a vs b")
    table.add_column("joint", style="bold")
    for field in COMPARED_FIELDS:
        table.add_column(f"{field} a", justify="right")
        table.add_column(f"{field} b", justify="right")
    n_values = 0
    n_joints = 0
    n_missing = 0
    for row in rows:
        cells: list[Text | str] = [row.name]
        if row.missing is not None:
            n_missing += 1
        if row.differs:
            n_joints += 1
            n_values += len(row.differs)
        for field in COMPARED_FIELDS:
            for side in (row.a, row.b):
                if side is None:
                    cells.append(Text(row.missing or "", style="dim italic"))
                elif field in row.differs:
                    cells.append(Text(f"{format_value(side[field])} ≠", style=_DIFF_STYLE))
                else:
                    cells.append(format_value(side[field]))
        table.add_row(*cells)
    table.caption = (
        f"a = {a.kind} {a.source}, b = {b.kind} {b.source}; "
        f"{n_values} value(s) differ in {n_joints} joint(s); {n_missing} joint(s) missing on one side"
    )
    return table


def descriptions_to_json(desc: RobotDescription) -> list[dict[str, Any]]:
    """One JSON-ready object per joint, with every :class:`~bfc.robot.joints.JointLimits` field.

    Args:
        desc: The description.

    Returns:
        A list of dicts with keys name, type, lower, upper, limited, velocity, effort, nominal, qpos_address,
        qvel_address, obs_index, obs_vel_index, raw_lower, raw_upper, raw_unit, nominal_inside, unit.
    """
    return [j.to_dict() for j in desc.joints]
