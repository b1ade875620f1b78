"""Small robot description files written into tmp_path (no robot models are committed for these tests)."""

from __future__ import annotations

from pathlib import Path

import pytest

URDF_TEXT = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="upper"/>
  <link name="slider"/>
  <link name="wheel"/>
  <link name="sensor"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.818" upper="-0.888" effort="33.5" velocity="21.0"/>
  </joint>
  <joint name="lift" type="prismatic">
    <parent link="upper"/>
    <child link="slider"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.25" effort="100" velocity="0.5"/>
  </joint>
  <joint name="wheel_joint" type="continuous">
    <parent link="slider"/>
    <child link="wheel"/>
    <axis xyz="0 1 0"/>
    <limit effort="5" velocity="30"/>
  </joint>
  <joint name="sensor_mount" type="fixed">
    <parent link="upper"/>
    <child link="sensor"/>
  </joint>
</robot>
"""

# Joint order in the compiled model: root (free), hip, knee, slider, spin, ball, wrist.
# Actuator order (slider first) differs from joint order on purpose.
MJCF_TEXT = """<mujoco model="fixture">
  <compiler angle="degree" autolimits="true"/>
  <worldbody>
    <body name="base" pos="0 0 1">
      <freejoint name="root"/>
      <geom type="box" size=".1 .1 .1"/>
      <body name="thigh">
        <joint name="hip" type="hinge" axis="0 1 0" range="-30 60"/>
        <geom size=".05"/>
        <body name="shin">
          <joint name="knee" type="hinge" axis="0 1 0" range="-160 -50" limited="true"/>
          <geom size=".05"/>
          <body name="carriage">
            <joint name="slider" type="slide" axis="0 0 1" range="-0.1 0.2"/>
            <geom size=".05"/>
            <body name="rotor">
              <joint name="spin" type="hinge" axis="0 0 1" limited="false" range="-10 10"/>
              <geom size=".05"/>
              <body name="gimbal">
                <joint name="ball" type="ball"/>
                <geom size=".05"/>
                <body name="hand">
                  <joint name="wrist" type="hinge" axis="1 0 0" range="-90 90" actuatorfrcrange="-3 3"/>
                  <geom size=".05"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="slider_pos" joint="slider" kp="50" forcerange="-5 7"/>
    <motor name="hip_motor" joint="hip" ctrlrange="-1 1" gear="30"/>
    <motor name="wrist_motor" joint="wrist" ctrlrange="-2 2" gear="10"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0 1 1 0 0 0  0.2 -1.5 0.05 0.3  1 0 0 0  0.1"/>
  </keyframe>
</mujoco>
"""


@pytest.fixture(autouse=True)
def _cwd_in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # MuJoCo writes MUJOCO_LOG.TXT into the working directory when a model warns (Gymnasium's
    # half_cheetah.xml uses the deprecated 'settotalmass'); keep it out of the repository.
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def urdf_file(tmp_path: Path) -> Path:
    path = tmp_path / "two_link.urdf"
    path.write_text(URDF_TEXT)
    return path


@pytest.fixture
def mjcf_file(tmp_path: Path) -> Path:
    path = tmp_path / "fixture.xml"
    path.write_text(MJCF_TEXT)
    return path
