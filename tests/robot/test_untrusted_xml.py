"""Robot files from others are parsed without DTDs or entities: a billion-laughs URDF or MJCF is exit 2, at once."""

import pytest

from bfc.errors import BfcError
from bfc.robot import load_robot

BOMB = """<?xml version="1.0"?>
<!DOCTYPE {root} [
 <!ENTITY a "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa">
 <!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">
 <!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">
]>
<{root} name="&c;">{body}</{root}>
"""
EXTERNAL = """<?xml version="1.0"?>
<!DOCTYPE robot [<!ENTITY secret SYSTEM "file:///etc/hostname">]>
<robot name="&secret;"><link name="base"/></robot>
"""


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("bomb.urdf", BOMB.format(root="robot", body='<link name="base"/>')),
        ("bomb.xml", BOMB.format(root="mujoco", body="<worldbody/>")),
        ("external.urdf", EXTERNAL),
    ],
)
def test_dtds_and_entities_are_refused(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(BfcError, match="declares a DTD or entities") as err:
        load_robot(str(path))
    assert err.value.file == str(path) or str(err.value.file) == str(path)


def test_bundled_robots_still_load():
    from pathlib import Path

    robots = Path(__file__).resolve().parents[2] / "robots" / "go1"
    assert load_robot(str(robots / "go1.urdf")).joints
    assert load_robot(str(robots / "go1.xml")).joints
