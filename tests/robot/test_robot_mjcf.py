from __future__ import annotations

import math
from pathlib import Path

import pytest

from bfc.errors import BfcError
from bfc.robot import load_mjcf
from bfc.robot.mjcf import compiler_angle_is_degree


def test_hinge_and_slide_only_in_radians_with_raw_degrees(mjcf_file: Path) -> None:
    desc = load_mjcf(mjcf_file)
    assert desc.kind == "mjcf" and desc.nominal_source == "qpos0"
    assert [j.name for j in desc.joints] == ["hip", "knee", "slider", "spin", "wrist"]  # free and ball skipped
    hip = desc.joint("hip")
    assert hip.type == "hinge" and hip.limited  # limited="auto" + range, autolimits on
    assert (hip.lower, hip.upper) == pytest.approx((math.radians(-30), math.radians(60)))
    assert (hip.raw_lower, hip.raw_upper, hip.raw_unit) == (-30.0, 60.0, "deg")
    knee = desc.joint("knee")
    assert (knee.raw_lower, knee.raw_upper) == (-160.0, -50.0)
    slider = desc.joint("slider")
    assert (slider.type, slider.lower, slider.upper, slider.raw_unit) == ("slide", -0.1, 0.2, "m")
    spin = desc.joint("spin")
    assert (spin.limited, spin.lower, spin.upper, spin.raw_lower) == (False, None, None, None)
    assert all(j.velocity is None for j in desc.joints)


def test_addresses_skip_free_and_ball(mjcf_file: Path) -> None:
    desc = load_mjcf(mjcf_file)
    addresses = {j.name: (j.qpos_address, j.qvel_address) for j in desc.joints}
    # free joint: 7 qpos / 6 dofs; ball: 4 qpos / 3 dofs
    assert addresses == {"hip": (7, 6), "knee": (8, 7), "slider": (9, 8), "spin": (10, 9), "wrist": (15, 13)}


def test_effort_from_actuators_via_trnid_and_actuatorfrcrange(mjcf_file: Path) -> None:
    desc = load_mjcf(mjcf_file)
    assert desc.joint("hip").effort == pytest.approx(30.0)  # motor: ctrlrange 1 * gear 30
    assert desc.joint("slider").effort == pytest.approx(7.0)  # position actuator forcerange (-5, 7)
    assert desc.joint("wrist").effort == pytest.approx(3.0)  # joint actuatorfrcrange wins over the motor's 20
    assert desc.joint("knee").effort is None  # no actuator
    assert desc.joint("spin").effort is None


def test_nominal_from_qpos0_and_keyframe(mjcf_file: Path) -> None:
    desc = load_mjcf(mjcf_file)
    assert desc.joint("knee").nominal == 0.0
    assert desc.joint("knee").nominal_inside is False
    home = load_mjcf(mjcf_file, keyframe="home")
    assert home.nominal_source == "keyframe 'home'"
    assert [j.nominal for j in home.joints] == pytest.approx([0.2, -1.5, 0.05, 0.3, 0.1])
    assert home.joint("knee").nominal_inside is True


def test_unknown_keyframe_lists_keyframes(mjcf_file: Path) -> None:
    with pytest.raises(BfcError, match="'home'") as err:
        load_mjcf(mjcf_file, keyframe="stand")
    assert "stand" in str(err.value) and err.value.file == str(mjcf_file)


def test_radian_compiler_and_default_degree(tmp_path: Path) -> None:
    body = "<worldbody><body><joint name='h' range='-1 1'/><geom size='.1'/></body></worldbody>"
    radian = tmp_path / "radian.xml"
    radian.write_text(f"<mujoco><compiler angle='radian'/>{body}</mujoco>")
    default = tmp_path / "default.mjcf"
    default.write_text(f"<mujoco>{body}</mujoco>")
    j_rad = load_mjcf(radian).joint("h")
    assert (j_rad.lower, j_rad.raw_lower, j_rad.raw_unit) == (-1.0, -1.0, "rad")
    j_deg = load_mjcf(default).joint("h")  # MuJoCo's default angle unit is degree
    assert j_deg.lower == pytest.approx(math.radians(-1)) and (j_deg.raw_lower, j_deg.raw_unit) == (-1.0, "deg")


def test_compiler_angle_found_through_include(tmp_path: Path) -> None:
    (tmp_path / "robot.xml").write_text(
        "<mujoco><compiler angle='radian'/><worldbody><body><joint name='h' range='-1 1'/><geom size='.1'/>"
        "</body></worldbody></mujoco>"
    )
    scene = tmp_path / "scene.xml"
    scene.write_text("<mujoco><include file='robot.xml'/></mujoco>")
    assert compiler_angle_is_degree(scene) is False
    assert load_mjcf(scene).joint("h").raw_unit == "rad"


@pytest.mark.parametrize(
    "text",
    [
        "<mujoco><worldbody><body>",
        "<mujoco><worldbody><body><joint range='1 2' limited='maybe'/></body></worldbody></mujoco>",
        "<mujoco><worldbody><geom type='nonsense' size='1'/></worldbody></mujoco>",
        "<notmujoco/>",
        "<mujoco><include file='missing.xml'/></mujoco>",
    ],
)
def test_bad_mjcf_is_a_one_line_bfc_error(tmp_path: Path, text: str) -> None:
    path = tmp_path / "bad.xml"
    path.write_text(text)
    with pytest.raises(BfcError, match="MuJoCo cannot load") as err:
        load_mjcf(path)
    assert "\n" not in err.value.message


def test_missing_mjcf(tmp_path: Path) -> None:
    with pytest.raises(BfcError, match="not found"):
        load_mjcf(tmp_path / "nope.xml")
