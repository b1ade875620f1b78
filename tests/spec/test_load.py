"""Loading spec files: every way a file can be wrong gives one BfcSpecError, never a crash or code execution."""

from __future__ import annotations

from pathlib import Path

import pytest

from bfc.errors import BfcSpecError
from bfc.spec import LoadedSpec, load_spec, parse_spec

REPO = Path(__file__).resolve().parents[2]
CARTPOLE = REPO / "specs" / "cartpole" / "quadratic.yaml"

GOOD = """\
env: CartPole-v1
barriers:
  - name: pole_angle
    type: quadratic
    indices: [2]
    velocity_indices: [3]
    bounds: [[-0.2, 0.2]]
    delta: {a: 1.0}
"""


@pytest.fixture(autouse=True)
def _cwd_in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)


def write(tmp_path: Path, text: str | bytes, name: str = "spec.yaml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def load_error(path: Path) -> str:
    with pytest.raises(BfcSpecError) as info:
        load_spec(path)
    text = info.value.paragraph()
    assert text.startswith(str(path)), text
    # One problem ends with ". Fix: ..."; several are listed as "'field': message (fix: ...)" each.
    assert "Fix: " in text or (" problems: " in text and "(fix: " in text), text
    assert "\n" not in text
    return text


def test_load_bundled_spec() -> None:
    loaded = load_spec(CARTPOLE)
    assert isinstance(loaded, LoadedSpec)
    assert loaded.path == CARTPOLE
    assert loaded.path.is_absolute()
    assert loaded.base_dir == CARTPOLE.parent
    assert loaded.text == CARTPOLE.read_text(encoding="utf-8")


def test_load_relative_path_is_made_absolute(tmp_path: Path) -> None:
    write(tmp_path, GOOD)
    loaded = load_spec("spec.yaml")
    assert loaded.path == (tmp_path / "spec.yaml").resolve()
    assert loaded.base_dir == tmp_path.resolve()


def test_load_accepts_str() -> None:
    assert load_spec(str(CARTPOLE)).spec == load_spec(CARTPOLE).spec


def test_parse_spec_without_file_has_no_file_in_message() -> None:
    with pytest.raises(BfcSpecError) as info:
        parse_spec({"env": "CartPole-v1"})
    assert info.value.file is None
    assert info.value.paragraph().startswith("field 'barriers'")


def test_missing_file(tmp_path: Path) -> None:
    text = load_error(tmp_path / "nope.yaml")
    assert "spec file not found" in text


def test_directory_given(tmp_path: Path) -> None:
    text = load_error(tmp_path)
    assert "spec path is not a file" in text


def test_not_utf8(tmp_path: Path) -> None:
    text = load_error(write(tmp_path, b"\xff\xfe\x00env: x\n"))
    assert "cannot read the spec" in text
    assert "UTF-8" in text


@pytest.mark.parametrize(
    ("text", "where"),
    [
        ("env: [unclosed", "line 1"),
        ("env:\n\tid: CartPole-v1\n", "line 2, column 1"),
        ("env: CartPole-v1\n  barriers: x\n bad: [\n", "line"),
        ('env: "unterminated\n', "line"),
        ("a: b: c\n", "line 1"),
        ("env: x\x00\n", ""),
    ],
    ids=["unclosed", "tab", "indent", "quote", "colon", "nul"],
)
def test_yaml_syntax_error(tmp_path: Path, text: str, where: str) -> None:
    message = load_error(write(tmp_path, text))
    assert "YAML syntax error" in message
    assert where in message
    assert "Fix: correct the YAML syntax" in message


def test_tab_error_names_the_tab(tmp_path: Path) -> None:
    assert "'\\t'" in load_error(write(tmp_path, "env:\n\tid: CartPole-v1\n"))


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("- env: CartPole-v1\n- barriers: []\n", "a list"),
        ("42\n", "a int"),
        ("just a string\n", "a str"),
        ("", "empty"),
        ("# only a comment\n", "empty"),
        ("~\n", "empty"),
    ],
    ids=["list", "int", "str", "empty", "comment", "null"],
)
def test_yaml_that_is_not_a_mapping(tmp_path: Path, text: str, kind: str) -> None:
    message = load_error(write(tmp_path, text))
    assert "the spec must be a mapping" in message
    assert f"the file is {kind}" in message


@pytest.mark.parametrize(
    "tag",
    [
        '!!python/object/apply:os.system ["touch pwned"]',
        "!!python/object/new:os.system [touch pwned]",
        "!!python/object:builtins.dict {}",
        "!!python/name:os.system",
        "!!python/module:os",
    ],
    ids=["apply", "new", "object", "name", "module"],
)
def test_python_tags_are_rejected_not_executed(tmp_path: Path, tag: str) -> None:
    message = load_error(write(tmp_path, f"env: {tag}\nbarriers: []\n"))
    assert "could not determine a constructor" in message
    assert not (tmp_path / "pwned").exists()


def test_multiple_problems_reported_together(tmp_path: Path) -> None:
    text = GOOD.replace("delta: {a: 1.0}", "delta: {a: -1.0}\n    gamma: 0\n    hdott: none")
    with pytest.raises(BfcSpecError) as info:
        load_spec(write(tmp_path, text))
    message = info.value.paragraph()
    assert message.startswith(f"{tmp_path / 'spec.yaml'}: 3 problems: ")
    for field in ("barriers.0.delta.a", "barriers.0.gamma", "barriers.0.hdott"):
        assert f"'{field}'" in message
    assert "\n" not in message


def test_missing_env_and_barriers_are_two_problems(tmp_path: Path) -> None:
    message = load_error(write(tmp_path, "robot: env\n"))
    assert "2 problems" in message
    assert "'env': Field required" in message
    assert "'barriers': Field required" in message


def test_deeply_nested_yaml_is_a_spec_error(tmp_path: Path) -> None:
    # Garbage input must give a BfcSpecError; PyYAML's composer recurses once per nesting level.
    depth = 2000
    load_error(write(tmp_path, "trainer: " + "[" * depth + "]" * depth + "\n"))
