from __future__ import annotations

from pathlib import Path

import pytest

from bfc.errors import BfcError
from bfc.robot import load_urdf


def test_movable_joints_limits_and_addresses(urdf_file: Path) -> None:
    desc = load_urdf(urdf_file)
    assert desc.kind == "urdf"
    assert desc.source == str(urdf_file)
    assert desc.nominal_source == "URDF zero pose"
    assert [j.name for j in desc.joints] == ["shoulder", "lift", "wheel_joint"]  # fixed joint skipped
    shoulder, lift, wheel = desc.joints
    assert (shoulder.type, shoulder.lower, shoulder.upper, shoulder.limited) == ("revolute", -2.818, -0.888, True)
    assert (shoulder.velocity, shoulder.effort) == (21.0, 33.5)
    assert shoulder.raw_unit == "rad" and shoulder.raw_lower == -2.818
    assert (lift.type, lift.lower, lift.upper, lift.raw_unit) == ("prismatic", -0.1, 0.25, "m")
    assert (wheel.type, wheel.lower, wheel.upper, wheel.limited) == ("continuous", None, None, False)
    assert (wheel.velocity, wheel.effort) == (30.0, 5.0)
    assert [(j.qpos_address, j.qvel_address) for j in desc.joints] == [(0, 0), (1, 1), (2, 2)]
    assert all(j.nominal == 0.0 for j in desc.joints)
    assert shoulder.nominal_inside is False  # zero pose is outside the knee-like range
    assert lift.nominal_inside is True
    assert wheel.nominal_inside is None
    assert all(j.obs_index is None for j in desc.joints)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(BfcError, match="not found") as err:
        load_urdf(tmp_path / "nope.urdf")
    assert err.value.file and err.value.fix


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("<robot name='r'><link name='a'>", "well-formed"),
        ("<mujoco model='m'/>", "root element is <mujoco>"),
        ("<robot><link name='a'/></robot>", "name"),
        ("<robot name='r'><link name='a'/><joint name='j' type='revolute'><parent link='a'/></joint></robot>", "URDF"),
        (
            "<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
            "<parent link='a'/><child link='b'/></joint></robot>",
            "no <limit>",
        ),
        (
            "<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
            "<parent link='a'/><child link='b'/><limit lower='1' upper='-1' effort='1' velocity='1'/></joint></robot>",
            "above upper",
        ),
        (
            "<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
            "<parent link='a'/><child link='b'/><limit lower='x' upper='1' effort='1' velocity='1'/></joint></robot>",
            "URDF",
        ),
    ],
)
def test_bad_urdf_is_a_bfc_error(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(BfcError, match=match) as err:
        load_urdf(path)
    assert str(path) in str(err.value)
