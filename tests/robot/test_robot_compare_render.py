from __future__ import annotations

import json
from dataclasses import replace

from rich.console import Console
from rich.text import Text

from bfc.robot import (
    JointLimits,
    RobotDescription,
    compare_descriptions,
    descriptions_to_json,
    render_bounds_table,
    render_comparison_table,
)


def j(name: str, lower: float = -1.0, upper: float = 1.0, **kw: object) -> JointLimits:
    base = JointLimits(name, "hinge", lower, upper, True, None, None, 0.0, 0, 0)
    return replace(base, **kw)


A = RobotDescription("go1.urdf", "urdf", (j("hip", velocity=30.0), j("thigh"), j("calf", -2.818, -0.888)), "zero")
B = RobotDescription(
    "go1.xml", "mjcf", (j("hip", velocity=None), j("thigh", upper=1.0 + 1e-9), j("calf", -2.72, -0.888), j("toe")), "q"
)


def as_text(table: object) -> str:
    console = Console(record=True, width=250)
    console.print(table)
    return console.export_text()


def test_compare_marks_differences_and_missing() -> None:
    rows = compare_descriptions(A, B)
    assert [r.name for r in rows] == ["hip", "thigh", "calf", "toe"]  # a's order, then b's extras
    hip, thigh, calf, toe = rows
    assert hip.differs == {"velocity"}  # value against None differs
    assert thigh.same and not thigh.differs  # below 1e-6
    assert calf.differs == {"lower"}
    assert calf.a["lower"] == -2.818 and calf.b["lower"] == -2.72
    assert toe.missing == "missing in a" and toe.a is None
    rows_ba = compare_descriptions(B, A)
    assert rows_ba[-1].missing == "missing in b"


def test_comparison_table_styles_differing_cells_and_counts() -> None:
    table = render_comparison_table(A, B)
    headers = [c.header for c in table.columns]
    assert headers[:5] == ["joint", "lower a", "lower b", "upper a", "upper b"]
    lower_b_cells = list(table.columns[2].cells)
    assert isinstance(lower_b_cells[2], Text) and lower_b_cells[2].style == "bold red"
    assert "≠" in lower_b_cells[2].plain
    assert not isinstance(lower_b_cells[1], Text)  # thigh lower equal: plain string
    text = as_text(table)
    assert "2 value(s) differ in 2 joint(s); 1 joint(s) missing on one side" in text
    assert "missing in a" in text


def test_bounds_table_columns_and_inside_marks() -> None:
    desc = RobotDescription(
        "x.xml",
        "mjcf",
        (j("hip"), j("calf", -2.818, -0.888), JointLimits("spin", "hinge", None, None, False, None, None, 0, 3, 3)),
        "qpos0",
    )
    table = render_bounds_table(desc)
    assert [c.header for c in table.columns] == [
        "joint", "type", "lower", "upper", "velocity", "effort", "nominal", "inside", "qpos", "qvel", "obs", "obs_vel",
    ]  # fmt: skip
    inside = [c.plain for c in table.columns[7].cells]
    assert inside == ["✓", "✗", "-"]
    text = as_text(table)
    assert "-2.8180" in text and "-0.8880" in text
    assert "OUTSIDE the limits for 1 joint(s): calf" in text


def test_json_has_every_field() -> None:
    rows = descriptions_to_json(A)
    json.dumps(rows)
    assert [r["name"] for r in rows] == ["hip", "thigh", "calf"]
    expected = {
        "name", "type", "lower", "upper", "limited", "velocity", "effort", "nominal", "qpos_address", "qvel_address",
        "obs_index", "obs_vel_index", "raw_lower", "raw_upper", "raw_unit", "nominal_inside", "unit",
        "mimic", "nominal_position",  # added with mimic joints and the strict (compile's) nominal rule
    }  # fmt: skip
    assert set(rows[0]) == expected
    assert rows[2]["nominal_inside"] is False
