"""A robot file bounds an env's observation by index: ``indices`` with ``bounds: {from: robot, joints: [...]}``."""

import pytest
import yaml

from bfc.compiler import compile_spec
from bfc.errors import BfcSpecError

URDF = """<robot name="cartpole">
  <link name="rail"/><link name="cart"/><link name="pole"/>
  <joint name="slider" type="prismatic"><parent link="rail"/><child link="cart"/>
    <limit lower="-2.4" upper="2.4" effort="10" velocity="5"/></joint>
  <joint name="hinge" type="revolute"><parent link="cart"/><child link="pole"/>
    <limit lower="-0.2" upper="0.2" effort="0" velocity="10"/></joint>
</robot>
"""


def _spec(tmp_path, **barrier):
    (tmp_path / "cartpole.urdf").write_text(URDF)
    base = {"name": "cart_and_pole", "type": "quadratic", "delta": {"a": 1.0}, "indices": [0, 2],
            "velocity_indices": [1, 3], "bounds": {"from": "robot", "joints": ["slider", "hinge"]}}  # fmt: skip
    raw = {"env": "CartPole-v1", "robot": "cartpole.urdf", "barriers": [base | barrier]}
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_indices_take_the_limits_of_the_named_robot_joints(tmp_path):
    barrier = compile_spec(_spec(tmp_path)).resolved.barriers[0]
    cart, pole = barrier.entries
    assert (cart.obs_index, cart.lower, cart.upper, cart.provenance.joint) == (0, -2.4, 2.4, "slider")
    assert (pole.obs_index, pole.lower, pole.upper, pole.provenance.joint) == (2, -0.2, 0.2, "hinge")
    assert pole.nominal_source == "env reset(seed=0) observation"  # where the env starts, not the URDF's zero


def test_indices_with_from_robot_but_no_joint_names_lead_to_the_design(tmp_path):
    with pytest.raises(BfcSpecError) as err:
        compile_spec(_spec(tmp_path, bounds={"from": "robot"}))
    assert err.value.field == "barriers.0.bounds" and "bounds: {from: robot, joints:" in err.value.fix


def test_names_must_fit_the_indices_and_the_robot(tmp_path):
    with pytest.raises(BfcSpecError, match="1 joint names for 2 indices"):
        compile_spec(_spec(tmp_path, bounds={"from": "robot", "joints": ["slider"]}))
    with pytest.raises(BfcSpecError, match="not joints of cartpole.urdf") as err:
        compile_spec(_spec(tmp_path, bounds={"from": "robot", "joints": ["slider", "elbow"]}))
    assert err.value.field == "barriers.0.bounds.joints"


def test_joints_selector_and_bounds_joints_together_are_refused(tmp_path):
    with pytest.raises(BfcSpecError, match="goes with 'indices'"):
        compile_spec(_spec(tmp_path, indices=None, velocity_indices=None, joints=["hinge"]))


def test_a_joint_the_env_does_not_observe_points_to_the_index_design(tmp_path):
    spec = _spec(tmp_path, indices=None, velocity_indices=None, joints=["hinge"], bounds={"from": "robot"})
    with pytest.raises(BfcSpecError, match="not in the observation") as err:
        compile_spec(spec)
    assert "bounds: {from: robot, joints: [...]}" in err.value.fix


def test_a_mimic_joint_is_refused_naming_its_parent(tmp_path):
    gripper = """<robot name="gripper">
  <link name="base"/><link name="left"/><link name="right"/>
  <joint name="left_finger" type="prismatic"><parent link="base"/><child link="left"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="right_finger" type="prismatic"><parent link="base"/><child link="right"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/>
    <mimic joint="left_finger" multiplier="1" offset="0"/></joint>
</robot>
"""
    (tmp_path / "gripper.urdf").write_text(gripper)
    raw = {"env": "CartPole-v1", "robot": "gripper.urdf",
           "barriers": [{"name": "g", "type": "quadratic", "delta": {"a": 1.0}, "joints": ["right_finger"],
                         "bounds": {"from": "robot"}}]}  # fmt: skip
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(BfcSpecError, match="'right_finger' follows 'left_finger'") as err:
        compile_spec(path)
    assert "constrain the parent joint" in err.value.fix
