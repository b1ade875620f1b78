"""`bfc inspect bounds` as a user runs it: compile's nominal rule, `--tol`, mimic and skipped joints."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from typer.testing import CliRunner, Result

from bfc.cli import app

UserError = Callable[[Result], str]

URDF_RAD = """<robot name="r">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="hip" type="revolute"><parent link="a"/><child link="b"/>
    <limit lower="-0.802851" upper="0.802851"/></joint>
  <joint name="knee" type="revolute"><parent link="b"/><child link="c"/><limit lower="-1.570796" upper="0"/></joint>
</robot>
"""
MJCF_DEG = """<mujoco><compiler angle="degree"/><worldbody>
  <body><freejoint name="root"/><geom size=".1"/>
    <body><joint name="hip" range="-46 46"/><geom size=".1"/>
      <body><joint name="knee" range="-90 0"/><geom size=".1"/></body></body></body>
</worldbody></mujoco>
"""
MIMIC_URDF = """<robot name="gripper">
  <link name="base"/><link name="left"/><link name="right"/><link name="cam"/>
  <joint name="finger_left" type="prismatic"><parent link="base"/><child link="left"/>
    <limit lower="-0.01" upper="0.04" effort="10" velocity="0.1"/></joint>
  <joint name="finger_right" type="prismatic"><parent link="base"/><child link="right"/>
    <limit lower="-0.04" upper="0.01" effort="10" velocity="0.1"/><mimic joint="finger_left" multiplier="-1"/></joint>
  <joint name="camera_mount" type="fixed"><parent link="base"/><child link="cam"/></joint>
</robot>
"""


def invoke(runner: CliRunner, *args: str | Path) -> Result:
    return runner.invoke(app, [str(a) for a in args])


def flat(result: Result) -> str:
    """stdout on one line: table captions wrap at the table's width."""
    assert result.exit_code == 0, f"{result.exception!r}\n{result.output}"
    return " ".join(result.stdout.split())


def files(tmp_path: Path) -> tuple[Path, Path]:
    urdf, mjcf = tmp_path / "r.urdf", tmp_path / "r.xml"
    urdf.write_text(URDF_RAD)
    mjcf.write_text(MJCF_DEG)
    return urdf, mjcf


def test_walker2d_nominal_on_its_upper_limit_is_on_bound(runner: CliRunner) -> None:
    out = flat(invoke(runner, "inspect", "bounds", "Walker2d-v5"))
    assert "│ thigh_joint │ hinge │ -2.6180 │ 0.0000 │ - │ 100.0000 │ 0.0000 │ on bound │" in out
    assert "│ foot_joint │ hinge │ -0.7854 │ 0.7854 │ - │ 100.0000 │ 0.0000 │ ✓ │" in out
    assert "nominal ON A BOUND for 4 joint(s)" in out
    assert "bfc compile needs lower < nominal < upper" in out
    assert "negative margin" in out and "(0, 1]" in out


def test_json_has_the_nominal_position(runner: CliRunner) -> None:
    rows = json.loads(invoke(runner, "inspect", "bounds", "Walker2d-v5", "--json").stdout)
    by_name = {r["name"]: r for r in rows}
    assert by_name["thigh_joint"]["nominal_position"] == "on bound"
    assert by_name["thigh_joint"]["nominal_inside"] is True  # inclusive, as before
    assert by_name["foot_joint"]["nominal_position"] == "inside"
    assert by_name["rootx"]["nominal_position"] is None


def test_compare_counts_only_differences_above_the_tolerance(runner: CliRunner, tmp_path: Path) -> None:
    urdf, mjcf = files(tmp_path)
    out = flat(invoke(runner, "inspect", "bounds", urdf, "--compare", mjcf))
    assert "0 value(s) differ in 0 joint(s)" in out
    assert "tolerance 0.0001" in out and "3 smaller difference(s) shown as Δ, not counted" in out
    assert "Δ -4.6e-07" in out and "≠" not in out
    tight = flat(invoke(runner, "inspect", "bounds", urdf, "--compare", mjcf, "--tol", "1e-8"))
    assert "3 value(s) differ in 2 joint(s)" in tight and "≠" in tight
    loose = flat(invoke(runner, "inspect", "bounds", urdf, "--compare", mjcf, "--tol", "0.01"))
    assert "0 value(s) differ" in loose


def test_compare_json_has_deltas_and_the_tolerance(runner: CliRunner, tmp_path: Path) -> None:
    urdf, mjcf = files(tmp_path)
    rows = json.loads(invoke(runner, "inspect", "bounds", urdf, "--compare", mjcf, "--json", "--tol", "1e-8").stdout)
    hip = rows[0]
    assert hip["name"] == "hip" and hip["tolerance"] == 1e-8
    assert hip["differs"] == ["lower", "upper"]
    assert 1e-7 < -hip["delta"]["lower"] < 1e-6


def test_bad_tolerance_is_a_user_error(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    urdf, mjcf = files(tmp_path)
    message = user_error(invoke(runner, "inspect", "bounds", urdf, "--compare", mjcf, "--tol", "-1"))
    assert "tolerance" in message and "--tol" in message


def test_mimic_and_skipped_joints_are_shown(runner: CliRunner, tmp_path: Path) -> None:
    path = tmp_path / "gripper.urdf"
    path.write_text(MIMIC_URDF)
    out = flat(invoke(runner, "inspect", "bounds", path))
    assert "mimics" in out and "finger_left x-1" in out
    assert "skipped, no single position to bound: camera_mount (fixed)" in out
    rows = json.loads(invoke(runner, "inspect", "bounds", path, "--json").stdout)
    assert rows[1]["mimic"] == {"joint": "finger_left", "multiplier": -1.0, "offset": 0.0}


def test_free_joint_of_an_mjcf_is_listed_as_skipped(runner: CliRunner, tmp_path: Path) -> None:
    _, mjcf = files(tmp_path)
    assert "skipped, no single position to bound: root (free)" in flat(invoke(runner, "inspect", "bounds", mjcf))


WALKER_SPEC = """\
env: Walker2d-v5
robot: env
barriers:
  - name: joints
    type: quadratic
    joints: ['thigh*', 'leg*', 'foot*']
    bounds: {from: robot}
    delta: {a: 0.1}
    nominal_check: warn
"""


def test_compile_summary_marks_the_same_joints_on_bound(runner: CliRunner, tmp_path: Path) -> None:
    spec = tmp_path / "walker.yaml"
    spec.write_text(WALKER_SPEC)
    compiled = flat(invoke(runner, "compile", spec, "--no-lock"))
    inspected = flat(invoke(runner, "inspect", "bounds", "Walker2d-v5"))
    for joint in ("thigh_joint", "leg_joint", "thigh_left_joint", "leg_left_joint"):
        assert f"│ {joint} │" in compiled
        assert f"│ 0.0000 │ on bound │ Walker2d-v5: {joint} [-2.618, 0]" in compiled
        assert f"│ {joint} │ hinge │ -2.6180 │ 0.0000 │ - │ 100.0000 │ 0.0000 │ on bound │" in inspected
    assert "│ 0.0000 │ yes │ Walker2d-v5: foot_joint" in compiled


def test_the_cli_default_tolerance_is_the_library_one(runner: CliRunner) -> None:
    from bfc.robot.compare import TOLERANCE

    assert TOLERANCE == 1e-4
    assert "--tol" in " ".join(invoke(runner, "inspect", "bounds", "--help").stdout.split())
