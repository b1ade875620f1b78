"""What ``bfc inspect bounds`` shows agrees with what ``bfc compile`` enforces.

The nominal rule (strictly inside, on a bound, outside) is one helper; comparisons count only differences
above a tolerance and show the deltas; mimic joints and skipped (fixed, free, floating) joints are listed.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
from rich.console import Console

from bfc.errors import BfcError
from bfc.robot import (
    NOMINAL_POSE_FIX,
    JointLimits,
    Mimic,
    RobotDescription,
    SkippedJoint,
    compare_descriptions,
    load_gym_env_model,
    load_mjcf,
    load_robot,
    load_urdf,
    nominal_position,
    render_bounds_table,
    render_comparison_table,
)

REPO = Path(__file__).resolve().parents[2]

# The same two joints written twice: radians rounded to 6 decimals (URDF) and whole degrees (MJCF).
# -46 deg = -0.8028514559... rad, so the files differ by about 4.6e-7 rad: rounding, not a difference.
URDF_RAD = """<robot name="r">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="hip" type="revolute"><parent link="a"/><child link="b"/>
    <limit lower="-0.802851" upper="0.802851"/></joint>
  <joint name="knee" type="revolute"><parent link="b"/><child link="c"/><limit lower="-1.570796" upper="0"/></joint>
</robot>
"""
MJCF_DEG = """<mujoco><compiler angle="degree"/><worldbody>
  <body><joint name="hip" range="-46 46"/><geom size=".1"/>
    <body><joint name="knee" range="-90 0"/><geom size=".1"/></body></body>
</worldbody></mujoco>
"""

MIMIC_URDF = """<robot name="gripper">
  <link name="base"/><link name="left"/><link name="right"/><link name="cam"/><link name="world"/>
  <joint name="float" type="floating"><parent link="world"/><child link="base"/></joint>
  <joint name="finger_left" type="prismatic"><parent link="base"/><child link="left"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/></joint>
  <joint name="finger_right" type="prismatic"><parent link="base"/><child link="right"/>
    <limit lower="-0.04" upper="0" effort="10" velocity="0.1"/>
    <mimic joint="finger_left" multiplier="-1" offset="0.001"/></joint>
  <joint name="camera_mount" type="fixed"><parent link="base"/><child link="cam"/></joint>
</robot>
"""

MIMIC_MJCF = """<mujoco><worldbody>
  <body><freejoint name="root"/><geom size=".1"/>
    <body><joint name="a" type="slide" range="0 0.04"/><geom size=".01"/></body>
    <body><joint name="b" type="slide" range="-0.04 0"/><geom size=".01"/></body>
    <body><joint name="spin" type="ball"/><geom size=".01"/></body>
  </body></worldbody>
  <equality><joint joint1="b" joint2="a" polycoef="0.001 -1 0 0 0"/></equality>
</mujoco>
"""


def hinge(name: str, lower: float, upper: float, **kw: object) -> JointLimits:
    return replace(JointLimits(name, "hinge", lower, upper, True, None, None, 0.0, 0, 0), **kw)


def as_text(renderable: object, width: int = 160) -> str:
    console = Console(record=True, width=width)
    console.print(renderable)
    return " ".join(console.export_text().split())  # one line: captions wrap at the table's width


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# --- the nominal rule -----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("lower", "upper", "nominal", "expected"),
    [
        (-1.0, 1.0, 0.0, "inside"),
        (-2.618, 0.0, 0.0, "on bound"),  # Walker2d's thigh and knee
        (0.0, 1.0, 0.0, "on bound"),
        (0.52, 1.22, 0.0, "outside"),  # Ant's ankles
        (-1.0, 1.0, 1.0 + 1e-12, "outside"),  # no tolerance: the numbers as read
        (-1.0, 1.0, math.nan, "outside"),
    ],
)
def test_nominal_position(lower: float, upper: float, nominal: float, expected: str) -> None:
    assert nominal_position(lower, upper, nominal) == expected


def test_joint_nominal_position_is_none_when_unlimited() -> None:
    spin = JointLimits("spin", "continuous", None, None, False, None, None, 0.0, 0, 0)
    assert spin.nominal_position is None
    knee = hinge("knee", -2.0, 0.0)
    assert knee.nominal_position == "on bound"
    assert knee.nominal_inside is True  # the inclusive flag keeps its meaning; the strict rule tells them apart
    assert knee.to_dict()["nominal_position"] == "on bound"


def test_walker2d_on_bound_is_shown_as_on_bound() -> None:
    desc = load_gym_env_model("Walker2d-v5")
    positions = {j.name: j.nominal_position for j in desc.limited_joints}
    assert positions["thigh_joint"] == positions["leg_joint"] == "on bound"
    assert positions["foot_joint"] == "inside"
    table = render_bounds_table(desc)
    inside = dict(zip([c for c in table.columns[0].cells], [c.plain for c in table.columns[7].cells], strict=True))
    assert inside["thigh_joint"] == "on bound" and inside["foot_joint"] == "✓"
    text = as_text(table)
    assert "ON A BOUND for 4 joint(s): thigh_joint, leg_joint, thigh_left_joint, leg_left_joint" in text


def test_inspect_and_compile_agree_on_walker2d(tmp_path: Path) -> None:
    from bfc.compiler import compile_spec

    spec = write(
        tmp_path,
        "walker.yaml",
        "env: Walker2d-v5\nrobot: env\nbarriers:\n  - name: joints\n    type: quadratic\n"
        "    joints: ['thigh*', 'leg*', 'foot*']\n    bounds: {from: robot}\n    delta: {a: 0.1}\n"
        "    nominal_check: warn\n",
    )
    entries = compile_spec(spec).resolved.barriers[0].entries
    desc = load_gym_env_model("Walker2d-v5")
    for entry in entries:
        assert entry.nominal_inside == (desc.joint(entry.name).nominal_position == "inside"), entry.name
    assert sorted(e.name for e in entries if not e.nominal_inside) == sorted(
        j.name for j in desc.limited_joints if j.nominal_position == "on bound"
    )


def test_hint_names_margin_and_the_soft_factor_range() -> None:
    desc = RobotDescription("x.xml", "mjcf", (hinge("knee", -2.0, 0.0),), "q")
    text = as_text(render_bounds_table(desc))
    assert "negative margin" in text and "margin: -0.05" in text
    assert "(0, 1]" in text
    assert "> 1" not in text and "widen it" not in text
    assert NOMINAL_POSE_FIX in text


def test_no_hint_when_every_nominal_is_inside() -> None:
    desc = RobotDescription("x.xml", "mjcf", (hinge("hip", -1.0, 1.0),), "q")
    assert "margin" not in as_text(render_bounds_table(desc))


def test_soft_factor_error_does_not_suggest_a_factor_above_one() -> None:
    joint = hinge("hip", -1.0, 1.0)
    with pytest.raises(BfcError) as err:
        joint.soft_limits(0.0)
    assert "(0, 1]" in (err.value.fix or "") and "> 1" not in (err.value.fix or "")
    assert "negative margin" in (err.value.fix or "")


# --- --compare tolerance and deltas -----------------------------------------------------------------------------


def test_rounding_differences_are_within_the_default_tolerance(tmp_path: Path) -> None:
    urdf = load_urdf(write(tmp_path, "r.urdf", URDF_RAD))
    mjcf = load_mjcf(write(tmp_path, "r.xml", MJCF_DEG))
    rows = compare_descriptions(urdf, mjcf)
    assert all(row.same for row in rows)
    hip = rows[0]
    assert hip.deltas["lower"] == pytest.approx(math.radians(-46) - -0.802851, abs=1e-12)
    assert 1e-7 < abs(hip.deltas["lower"]) < 1e-6
    assert hip.within_tolerance == {"lower", "upper"}
    text = as_text(render_comparison_table(urdf, mjcf))
    assert "0 value(s) differ in 0 joint(s)" in text
    assert "tolerance 0.0001" in text and "3 smaller difference(s) shown as Δ, not counted" in text
    assert "Δ -4.6e-07" in text and "≠" not in text


def test_a_tighter_tolerance_counts_them(tmp_path: Path) -> None:
    urdf = load_urdf(write(tmp_path, "r.urdf", URDF_RAD))
    mjcf = load_mjcf(write(tmp_path, "r.xml", MJCF_DEG))
    rows = compare_descriptions(urdf, mjcf, tol=1e-8)
    assert rows[0].differs == {"lower", "upper"} and rows[1].differs == {"lower"}  # knee upper: 0 both
    assert "3 value(s) differ in 2 joint(s)" in as_text(render_comparison_table(urdf, mjcf, tol=1e-8))
    assert rows[0].to_dict()["tolerance"] == 1e-8 and "lower" in rows[0].to_dict()["delta"]


def test_real_differences_show_their_delta() -> None:
    a = RobotDescription("a", "urdf", (hinge("calf", -2.6965, -0.9163, velocity=28.0, effort=33.5),), "z")
    b = RobotDescription("b", "mjcf", (replace(a.joints[0], lower=-2.818, velocity=None),), "q")
    (row,) = compare_descriptions(a, b)
    assert row.differs == {"lower", "velocity"}
    cell = list(render_comparison_table(a, b).columns[2].cells)[0]
    assert "≠" in cell.plain and "Δ -0.1215" in cell.plain


@pytest.mark.parametrize("tol", [-1e-4, math.nan, math.inf])
def test_bad_tolerance_is_a_bfc_error(tol: float) -> None:
    with pytest.raises(BfcError, match="tolerance"):
        compare_descriptions(RobotDescription("a", "urdf", (), "z"), RobotDescription("b", "urdf", (), "z"), tol=tol)


# --- mimic and skipped joints -----------------------------------------------------------------------------------


def test_urdf_mimic_and_skipped_joints(tmp_path: Path) -> None:
    desc = load_urdf(write(tmp_path, "gripper.urdf", MIMIC_URDF))
    assert desc.names == ("finger_left", "finger_right")
    assert desc.joint("finger_left").mimic is None
    assert desc.joint("finger_right").mimic == Mimic("finger_left", -1.0, 0.001)
    assert desc.skipped == (SkippedJoint("float", "floating"), SkippedJoint("camera_mount", "fixed"))
    assert desc.to_dict()["skipped"] == [
        {"name": "float", "type": "floating"},
        {"name": "camera_mount", "type": "fixed"},
    ]
    assert desc.joint("finger_right").to_dict()["mimic"] == {
        "joint": "finger_left",
        "multiplier": -1.0,
        "offset": 0.001,
    }
    table = render_bounds_table(desc)
    assert table.columns[-1].header == "mimics"
    assert [c for c in table.columns[-1].cells] == ["-", "finger_left x-1 +0.001"]
    text = as_text(table)
    assert "skipped, no single position to bound: float (floating), camera_mount (fixed)" in text


def test_urdf_mimic_defaults(tmp_path: Path) -> None:
    text = MIMIC_URDF.replace(' multiplier="-1" offset="0.001"', "")
    assert load_urdf(write(tmp_path, "g.urdf", text)).joint("finger_right").mimic == Mimic("finger_left", 1.0, 0.0)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('mimic joint="finger_left"', 'mimic joint="nope"', "mimics joint 'nope'"),
        ('mimic joint="finger_left"', "mimic", "without a 'joint' attribute"),
        ('multiplier="-1"', 'multiplier="two"', "non-numeric <mimic multiplier>"),
        ('<joint name="camera_mount"', "<joint", "no 'name' attribute"),
        ('<child link="cam"/>', "", "no <child link"),
    ],
)
def test_bad_mimic_or_joint_is_a_bfc_error(tmp_path: Path, old: str, new: str, match: str) -> None:
    with pytest.raises(BfcError, match=match):
        load_urdf(write(tmp_path, "g.urdf", MIMIC_URDF.replace(old, new)))


def test_mjcf_joint_equality_is_a_mimic_and_free_and_ball_are_skipped(tmp_path: Path) -> None:
    desc = load_mjcf(write(tmp_path, "g.xml", MIMIC_MJCF))
    assert desc.names == ("a", "b")
    assert desc.joint("b").mimic == Mimic("a", -1.0, 0.001) and desc.joint("a").mimic is None
    assert desc.skipped == (SkippedJoint("root", "free"), SkippedJoint("spin", "ball"))
    assert "root (free), spin (ball)" in as_text(render_bounds_table(desc))


def test_tables_without_mimic_or_skipped_joints_say_nothing_of_them() -> None:
    desc = load_gym_env_model("HalfCheetah-v5")
    table = render_bounds_table(desc)
    assert "mimics" not in [c.header for c in table.columns]
    assert "skipped" not in as_text(table)


def test_go1_urdf_lists_its_fixed_joints() -> None:
    desc = load_robot(str(REPO / "robots/go1/go1.urdf"))
    assert [s.name for s in desc.skipped] == ["imu_joint", "FR_foot_joint", "FL_foot_joint", "RR_foot_joint",
                                             "RL_foot_joint"]  # fmt: skip
    assert {s.type for s in desc.skipped} == {"fixed"}


# --- start-up: reading a URDF imports no mesh library -----------------------------------------------------------


def test_load_robot_of_a_urdf_imports_neither_trimesh_nor_yourdfpy() -> None:
    code = (
        "import sys, bfc\n"
        f"desc = bfc.robot.load_robot({str(REPO / 'robots/go1/go1.urdf')!r})\n"
        "assert len(desc.joints) == 12\n"
        "heavy = ('trimesh', 'yourdfpy', 'scipy', 'networkx', 'lxml', 'mujoco', 'numpy')\n"
        "heavy = [m for m in heavy if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO)
