from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from bfc.errors import BfcError
from bfc.robot import load_robot


def test_dispatch_by_suffix_and_base_dir(tmp_path: Path, urdf_file: Path, mjcf_file: Path) -> None:
    assert load_robot("two_link.urdf", base_dir=tmp_path).kind == "urdf"
    assert load_robot(str(mjcf_file), base_dir=Path("/elsewhere")).kind == "mjcf"  # absolute path kept
    home = load_robot("fixture.xml", base_dir=tmp_path, keyframe="home")
    assert home.nominal_source == "keyframe 'home'"
    assert load_robot("HalfCheetah-v5").kind == "gym"


def test_urdf_saved_as_xml_is_read_as_urdf(tmp_path: Path, urdf_file: Path) -> None:
    (tmp_path / "robot.xml").write_text(urdf_file.read_text())
    desc = load_robot("robot.xml", base_dir=tmp_path)
    assert desc.kind == "urdf" and desc.joint("shoulder").velocity == 21.0


def test_missing_file_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(BfcError, match="not found") as err:
        load_robot("robots/go1.urdf", base_dir=tmp_path)
    assert str(tmp_path) in str(err.value)
    with pytest.raises(BfcError, match="not found"):
        load_robot("scene.mjcf", base_dir=tmp_path)


def test_unsupported_existing_file(tmp_path: Path) -> None:
    (tmp_path / "robot.sdf").write_text("<sdf/>")
    with pytest.raises(BfcError, match="unsupported robot description format '.sdf'"):
        load_robot("robot.sdf", base_dir=tmp_path)


def test_keyframe_only_for_mjcf(tmp_path: Path, urdf_file: Path) -> None:
    with pytest.raises(BfcError, match="no keyframes"):
        load_robot("two_link.urdf", base_dir=tmp_path, keyframe="home")
    with pytest.raises(BfcError, match="init_qpos"):
        load_robot("Hopper-v5", keyframe="home")


def test_import_is_cheap() -> None:
    code = (
        "import sys, bfc.robot\n"
        "heavy = [m for m in ('mujoco', 'yourdfpy', 'gymnasium', 'rich', 'numpy') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
