"""The ``bfc`` command line: good input exits 0; any bad input exits 2 with one ``error: ... Fix: ...`` paragraph."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest
from typer.testing import CliRunner, Result

from bfc import __version__
from bfc.cli import app
from bfc.spec import spec_json_schema

REPO = Path(__file__).resolve().parents[2]
CARTPOLE = REPO / "specs" / "cartpole" / "quadratic.yaml"
GO1_URDF = REPO / "robots" / "go1" / "go1.urdf"
GO1_MJCF = REPO / "robots" / "go1" / "go1.xml"

UserError = Callable[[Result], str]

CARTPOLE_SPEC = """\
env: CartPole-v1
barriers:
  - name: pole_angle
    type: quadratic
    indices: [2]
    velocity_indices: [3]
    bounds: [[-0.2095, 0.2095]]
    delta: {a: 1.0}
    gamma: 1.0
    hdot: analytic
"""

ROBOT_SPEC = """\
env: CartPole-v1
robot: {robot}
barriers:
  - name: joints
    type: quadratic
    joints: [shoulder]
    bounds: {{from: robot}}
    delta: {{a: 1.0}}
"""

CHEETAH_SPEC = """\
env: HalfCheetah-v5
robot: env
barriers:
  - name: joint_angles
    type: quadratic
    joints: {joints}
    bounds: {{from: robot}}
    delta: {{a: 0.1}}
"""

URDF = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper"/>
  <link name="wheel"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="0.5" effort="30" velocity="20"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="upper"/>
    <child link="wheel"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
"""


def invoke(runner: CliRunner, *args: str | Path) -> Result:
    return runner.invoke(app, [str(a) for a in args])


def compile_text(runner: CliRunner, tmp_path: Path, text: str, *extra: str) -> tuple[Result, Path]:
    spec = tmp_path / "spec.yaml"
    spec.write_text(text, encoding="utf-8")
    return invoke(runner, "compile", spec, "--no-lock", *extra), spec


def assert_ok(result: Result) -> None:
    assert result.exit_code == 0, f"{result.exception!r}\n{result.output}"
    assert result.exception is None
    assert "Traceback" not in result.output


# --- help, version, schema ----------------------------------------------------------------------------------------


def test_help(runner: CliRunner) -> None:
    result = invoke(runner, "--help")
    assert_ok(result)
    for command in ("compile", "schema", "inspect"):
        assert command in result.stdout


@pytest.mark.parametrize("command", [["compile"], ["schema"], ["inspect"], ["inspect", "bounds"]])
def test_subcommand_help(runner: CliRunner, command: list[str]) -> None:
    assert_ok(invoke(runner, *command, "--help"))


def test_version(runner: CliRunner) -> None:
    # `--version` is documented as "Print the bfc version and exit"; it must not need a subcommand.
    result = invoke(runner, "--version")
    assert_ok(result)
    assert result.stdout == f"bfc {__version__}\n"


def test_schema_prints_json(runner: CliRunner) -> None:
    result = invoke(runner, "schema")
    assert_ok(result)
    assert json.loads(result.stdout) == spec_json_schema()


# --- compile: good input ------------------------------------------------------------------------------------------


def test_compile_writes_lock(runner: CliRunner, tmp_path: Path) -> None:
    lock = tmp_path / "x.lock.json"
    result = invoke(runner, "compile", CARTPOLE, "-o", lock)
    assert_ok(result)
    data = json.loads(lock.read_text(encoding="utf-8"))
    assert {"hash", "resolved"} <= set(data)
    assert data["resolved"]["env"]["id"] == "CartPole-v1"
    assert data["resolved"]["spec_file"] == "quadratic.yaml"
    assert data["hash"][:16] in result.stdout
    assert str(lock) in result.stdout.replace("\n", "")
    assert not list(tmp_path.glob(".x.lock.json.*")), "temporary file left behind"


def test_compile_json_matches_lock(runner: CliRunner, tmp_path: Path) -> None:
    lock = tmp_path / "x.lock.json"
    result = invoke(runner, "compile", CARTPOLE, "--json", "-o", lock)
    assert_ok(result)
    printed = json.loads(result.stdout)
    written = json.loads(lock.read_text(encoding="utf-8"))
    assert printed["hash"] == written["hash"]
    assert printed == written


def test_compile_is_deterministic(runner: CliRunner, tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert_ok(invoke(runner, "compile", CARTPOLE, "-o", a))
    assert_ok(invoke(runner, "compile", CARTPOLE, "-o", b))
    assert a.read_bytes() == b.read_bytes()


def test_compile_no_lock_writes_nothing(runner: CliRunner, tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(CARTPOLE.read_text(encoding="utf-8"), encoding="utf-8")
    result = invoke(runner, "compile", spec, "--no-lock")
    assert_ok(result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.yaml"]
    assert "lock written" not in result.stdout


def test_compile_no_lock_json(runner: CliRunner, tmp_path: Path) -> None:
    result = invoke(runner, "compile", CARTPOLE, "--no-lock", "--json")
    assert_ok(result)
    assert {"hash", "resolved"} <= set(json.loads(result.stdout))
    assert list(tmp_path.iterdir()) == []


def test_compile_default_lock_path(runner: CliRunner, tmp_path: Path) -> None:
    spec = tmp_path / "pole.yaml"
    spec.write_text(CARTPOLE_SPEC, encoding="utf-8")
    assert_ok(invoke(runner, "compile", spec))
    assert {"hash", "resolved"} <= set(json.loads((tmp_path / "pole.lock.json").read_text(encoding="utf-8")))


def test_compile_lock_into_new_directory(runner: CliRunner, tmp_path: Path) -> None:
    lock = tmp_path / "new" / "dir" / "x.lock.json"
    assert_ok(invoke(runner, "compile", CARTPOLE, "-o", lock))
    assert lock.is_file()


def test_compile_halfcheetah(runner: CliRunner, tmp_path: Path) -> None:
    result = invoke(runner, "compile", REPO / "specs" / "walkers" / "halfcheetah-quad.yaml", "--no-lock", "--json")
    assert_ok(result)
    entries = json.loads(result.stdout)["resolved"]["barriers"][0]["entries"]
    assert [e["name"] for e in entries] == ["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"]


def test_compile_robot_warning_still_exits_zero(runner: CliRunner, tmp_path: Path) -> None:
    assert_ok(invoke(runner, "compile", REPO / "specs" / "walkers" / "ant-quad.yaml", "--no-lock"))


# --- compile: bad input -------------------------------------------------------------------------------------------


def _bad(tmp_path: Path, text: str) -> tuple[Path, Path]:
    spec = tmp_path / "spec.yaml"
    spec.write_text(text, encoding="utf-8")
    return spec, spec


def case_unknown_key(tmp_path: Path) -> tuple[Path, Path]:
    return _bad(tmp_path, CARTPOLE_SPEC + "    colour: red\n")


def case_wrong_type(tmp_path: Path) -> tuple[Path, Path]:
    return _bad(tmp_path, CARTPOLE_SPEC.replace("gamma: 1.0", "gamma: high"))


def case_min_ge_max(tmp_path: Path) -> tuple[Path, Path]:
    return _bad(tmp_path, CARTPOLE_SPEC.replace("[[-0.2095, 0.2095]]", "[[0.2095, -0.2095]]"))


def case_delta_not_positive(tmp_path: Path) -> tuple[Path, Path]:
    return _bad(tmp_path, CARTPOLE_SPEC.replace("{a: 1.0}", "{a: 0}"))


def case_index_out_of_range(tmp_path: Path) -> tuple[Path, Path]:
    return _bad(tmp_path, CARTPOLE_SPEC.replace("indices: [2]", "indices: [7]"))


def case_unknown_joint(tmp_path: Path) -> tuple[Path, Path]:
    return _bad(tmp_path, CHEETAH_SPEC.format(joints="[nope]"))


def case_no_velocity_entry(tmp_path: Path) -> tuple[Path, Path]:
    return _bad(tmp_path, CARTPOLE_SPEC.replace("    velocity_indices: [3]\n", ""))


def case_missing_spec(tmp_path: Path) -> tuple[Path, Path]:
    spec = tmp_path / "missing.yaml"
    return spec, spec


def case_yaml_syntax(tmp_path: Path) -> tuple[Path, Path]:
    return _bad(tmp_path, "env: [unclosed\n")


def case_urdf_parse_error(tmp_path: Path) -> tuple[Path, Path]:
    robot = tmp_path / "broken.urdf"
    robot.write_text('<robot name="arm"><link name="base"></robot>', encoding="utf-8")
    spec, _ = _bad(tmp_path, ROBOT_SPEC.format(robot="broken.urdf"))
    return spec, robot


def case_mjcf_parse_error(tmp_path: Path) -> tuple[Path, Path]:
    robot = tmp_path / "broken.xml"
    robot.write_text("<mujoco><worldbody><body></mujoco>", encoding="utf-8")
    spec, _ = _bad(tmp_path, ROBOT_SPEC.format(robot="broken.xml"))
    return spec, robot


def case_unknown_env(tmp_path: Path) -> tuple[Path, Path]:
    return _bad(tmp_path, CARTPOLE_SPEC.replace("CartPole-v1", "CartPool-v1"))


BAD_CASES: dict[str, tuple[Callable[[Path], tuple[Path, Path]], str | None, tuple[str, ...]]] = {
    # name: (builder, field path or None, words the message must contain)
    "unknown_key": (case_unknown_key, "barriers.0.colour", ("Extra inputs are not permitted",)),
    "wrong_type": (case_wrong_type, "barriers.0.gamma", ("valid number", "'high'")),
    "min_ge_max": (case_min_ge_max, "barriers.0.bounds", ("min must be smaller than max",)),
    "delta_not_positive": (case_delta_not_positive, "barriers.0.delta.a", ("greater than 0",)),
    "index_out_of_range": (case_index_out_of_range, "barriers.0.indices", ("[7]", "out of range", "4 observation")),
    "unknown_joint": (case_unknown_joint, "barriers.0.joints", ("'nope'", "bthigh")),
    "no_velocity_entry": (case_no_velocity_entry, "barriers.0.hdot", ("velocity", "velocity_indices")),
    "missing_spec": (case_missing_spec, None, ("spec file not found",)),
    "yaml_syntax": (case_yaml_syntax, None, ("YAML syntax error at line", "expected")),
    "urdf_parse_error": (case_urdf_parse_error, "robot", ("not well-formed XML",)),
    "mjcf_parse_error": (case_mjcf_parse_error, "robot", ("MuJoCo cannot load the model",)),
    "unknown_env": (case_unknown_env, "env.id", ("'CartPool-v1'", "CartPole-v1")),
}


@pytest.mark.parametrize("name", list(BAD_CASES))
def test_compile_bad_input(runner: CliRunner, tmp_path: Path, user_error: UserError, name: str) -> None:
    build, field, words = BAD_CASES[name]
    spec, named_file = build(tmp_path)
    result = invoke(runner, "compile", spec, "-o", tmp_path / "out.lock.json")
    message = user_error(result)
    assert str(named_file) in message, message  # the broken file (a robot file is named after the spec)
    assert message.startswith(str(spec)) or message.startswith(str(named_file)), message
    if field is not None:
        assert f"field '{field}'" in message
    for word in words:
        assert word in message, message
    assert result.stdout == ""
    assert not (tmp_path / "out.lock.json").exists()


def test_robot_parse_error_comes_before_joint_mapping(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    spec, _ = case_urdf_parse_error(tmp_path)
    message = user_error(invoke(runner, "compile", spec, "--no-lock"))
    assert "observation" not in message
    assert "shoulder" not in message


def test_good_urdf_with_unobserved_joint(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    (tmp_path / "arm.urdf").write_text(URDF, encoding="utf-8")
    result, _ = compile_text(runner, tmp_path, ROBOT_SPEC.format(robot="arm.urdf"))
    message = user_error(result)
    assert "field 'barriers.0.joints'" in message
    assert "not in the observation of env 'CartPole-v1'" in message


def test_missing_robot_file(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    result, _ = compile_text(runner, tmp_path, ROBOT_SPEC.format(robot="nowhere.urdf"))
    message = user_error(result)
    assert "robot file 'nowhere.urdf' not found" in message
    assert "field 'robot'" in message


def test_robot_env_without_mujoco_model(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    result, _ = compile_text(runner, tmp_path, ROBOT_SPEC.format(robot="env"))
    assert "field 'robot'" in user_error(result)


def test_several_resolve_problems_in_one_paragraph(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    second = CARTPOLE_SPEC.split("barriers:\n", 1)[1].replace("pole_angle", "cart").replace("[2]", "[9]")
    text = CARTPOLE_SPEC.replace("indices: [2]", "indices: [7]") + second
    result, spec = compile_text(runner, tmp_path, text)
    message = user_error(result)
    assert message.startswith(f"{spec}: 2 problems: ")
    assert "'barriers.0.indices'" in message and "'barriers.1.indices'" in message


def test_bad_spec_leaves_existing_lock_untouched(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    lock = tmp_path / "x.lock.json"
    assert_ok(invoke(runner, "compile", CARTPOLE, "-o", lock))
    before = lock.read_bytes()
    stat = lock.stat()
    for name in ("unknown_key", "index_out_of_range", "yaml_syntax", "missing_spec"):
        spec, _ = BAD_CASES[name][0](tmp_path)
        user_error(invoke(runner, "compile", spec, "-o", lock))
        assert lock.read_bytes() == before
        assert lock.stat().st_mtime_ns == stat.st_mtime_ns
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_lock_output_is_a_directory(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    (tmp_path / "out").mkdir()
    message = user_error(invoke(runner, "compile", CARTPOLE, "-o", tmp_path / "out"))
    assert "cannot write the lock file" in message
    assert list((tmp_path / "out").iterdir()) == []


def test_lock_output_under_a_file(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    (tmp_path / "file").write_text("x")
    message = user_error(invoke(runner, "compile", CARTPOLE, "-o", tmp_path / "file" / "x.lock.json"))
    assert "cannot write the lock file" in message


def test_spec_path_is_a_directory(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    assert "spec path is not a file" in user_error(invoke(runner, "compile", tmp_path))


# --- compile: bad input that bfc currently lets through as a traceback or a broken barrier --------------------------


def test_infinite_env_dt(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    text = CARTPOLE_SPEC.replace("env: CartPole-v1", "env: {id: CartPole-v1, dt: .inf}")
    result, _ = compile_text(runner, tmp_path, text)
    assert "env.dt" in user_error(result)


def test_env_constructor_failure(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    # Gymnasium's MuJoCo envs raise OSError for a missing xml_file (and ZeroDivisionError for frame_skip: 0).
    text = CHEETAH_SPEC.format(joints="all").replace(
        "env: HalfCheetah-v5", "env: {id: HalfCheetah-v5, kwargs: {xml_file: /nonexistent/cheetah.xml}}"
    )
    result, _ = compile_text(runner, tmp_path, text)
    message = user_error(result)
    assert "field 'env" in message
    assert "cheetah.xml" in message


def test_empty_joint_list(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    # `indices: []` is rejected ("must not be empty"); `joints: []` compiles to a term with no entries, whose
    # evaluation then fails with IndexError.
    result, _ = compile_text(runner, tmp_path, CHEETAH_SPEC.format(joints="[]"))
    assert "barriers.0.joints" in user_error(result)


@pytest.mark.parametrize("command", ["compile", "inspect"])
def test_robot_path_with_unknown_user(runner: CliRunner, tmp_path: Path, user_error: UserError, command: str) -> None:
    # Path("~nosuchuser/x.urdf").expanduser() raises RuntimeError.
    robot = "~nosuchuser_bfc/arm.urdf"
    if command == "compile":
        result, _ = compile_text(runner, tmp_path, ROBOT_SPEC.format(robot=f'"{robot}"'))
    else:
        result = invoke(runner, "inspect", "bounds", robot)
    assert "nosuchuser_bfc" in user_error(result)


# --- inspect bounds -----------------------------------------------------------------------------------------------


@pytest.fixture
def urdf(tmp_path: Path) -> Path:
    path = tmp_path / "arm.urdf"
    path.write_text(URDF, encoding="utf-8")
    return path


def test_inspect_bounds_table(runner: CliRunner, urdf: Path) -> None:
    result = invoke(runner, "inspect", "bounds", urdf)
    assert_ok(result)
    out = result.stdout
    for word in ("joint", "lower", "upper", "shoulder", "revolute", "-1.5000", "0.5000", "spin", "continuous"):
        assert word in out, out
    assert "urdf" in out


def test_inspect_bounds_json(runner: CliRunner, urdf: Path) -> None:
    result = invoke(runner, "inspect", "bounds", urdf, "--json")
    assert_ok(result)
    rows = json.loads(result.stdout)
    assert isinstance(rows, list)
    assert [r["name"] for r in rows] == ["shoulder", "spin"]
    for row in rows:
        assert {"name", "type", "lower", "upper", "limited"} <= set(row)
    shoulder, spin = rows
    assert (shoulder["type"], shoulder["lower"], shoulder["upper"], shoulder["limited"]) == (
        "revolute",
        -1.5,
        0.5,
        True,
    )
    assert (spin["type"], spin["limited"]) == ("continuous", False)


def test_inspect_bounds_compare_go1(runner: CliRunner) -> None:
    result = invoke(runner, "inspect", "bounds", GO1_URDF, "--compare", GO1_MJCF)
    assert_ok(result)
    assert "≠" in result.stdout
    assert "FR_hip_joint" in result.stdout


def test_inspect_bounds_compare_json(runner: CliRunner) -> None:
    result = invoke(runner, "inspect", "bounds", GO1_URDF, "--compare", GO1_MJCF, "--json")
    assert_ok(result)
    rows = json.loads(result.stdout)
    assert isinstance(rows, list) and rows
    assert any(row.get("differs") for row in rows)


def test_inspect_bounds_compare_same_file_has_no_difference(runner: CliRunner, urdf: Path) -> None:
    result = invoke(runner, "inspect", "bounds", urdf, "--compare", urdf)
    assert_ok(result)
    assert "≠" not in result.stdout


@pytest.mark.parametrize("name", ["missing.urdf", "missing.xml"])
def test_inspect_bounds_missing_model(runner: CliRunner, tmp_path: Path, user_error: UserError, name: str) -> None:
    message = user_error(invoke(runner, "inspect", "bounds", tmp_path / name))
    assert "not found" in message
    assert name in message


def test_inspect_bounds_missing_compare(runner: CliRunner, urdf: Path, tmp_path: Path, user_error: UserError) -> None:
    assert "not found" in user_error(invoke(runner, "inspect", "bounds", urdf, "--compare", tmp_path / "no.xml"))


def test_inspect_bounds_malformed_urdf(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><joint>", encoding="utf-8")
    assert "not well-formed XML" in user_error(invoke(runner, "inspect", "bounds", path))


def test_inspect_bounds_unknown_env(runner: CliRunner, user_error: UserError) -> None:
    assert "NoSuchEnv-v0" in user_error(invoke(runner, "inspect", "bounds", "NoSuchEnv-v0"))


@pytest.mark.parametrize(
    "env_line", ["env: {id: CartPole-v1, backend: warp}", "env: {id: bfc/PointMass, backend: warp}"]
)
def test_physics_backend_on_an_env_without_one_is_a_user_error(
    runner: CliRunner, tmp_path: Path, user_error: UserError, env_line: str
) -> None:
    text = CARTPOLE_SPEC.replace("env: CartPole-v1", env_line)
    message = user_error(compile_text(runner, tmp_path, text)[0])
    assert "env.backend" in message and "spec.yaml" in message


def test_report_of_a_variant_with_no_runs_is_a_user_error(
    runner: CliRunner, tmp_path: Path, user_error: UserError
) -> None:
    from tests.experiment.test_report import make_walker_dir

    out = make_walker_dir(tmp_path / "cmp")
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    message = user_error(runner.invoke(app, ["report", str(out), "--variants", "vanilla,sac", "--no-evaluate"]))
    assert "--variants" in message and "sac" in message and "exponential, quadratic, vanilla" in message
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before  # no report, nothing written
    message = user_error(runner.invoke(app, ["report", str(out), "--seeds", "2-1", "--no-evaluate"]))
    assert "--seeds" in message
