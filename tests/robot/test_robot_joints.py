from __future__ import annotations

import json
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from bfc.errors import BfcError
from bfc.robot import JointLimits, RobotDescription


def joint(name: str = "j", lower: float | None = -1.0, upper: float | None = 1.0, nominal: float = 0.0) -> JointLimits:
    limited = lower is not None
    return JointLimits(name, "hinge" if limited else "continuous", lower, upper, limited, None, None, nominal, 0, 0)


def test_go1_knee_soft_limits_stay_inside_and_centred() -> None:
    # mujoco_playground scales (-2.818, -0.888) around zero, giving (-2.536, -0.799): above the hard upper limit.
    knee = joint("FR_calf_joint", -2.818, -0.888)
    lo, hi = knee.soft_limits(0.9)
    assert -2.818 < lo < hi < -0.888
    assert (lo + hi) / 2 == pytest.approx(-1.853)
    assert hi - lo == pytest.approx(0.9 * (2.818 - 0.888))
    assert (lo, hi) == pytest.approx((-2.7215, -0.9845))


def test_soft_limits_factor_one_is_the_hard_range_and_margin_shrinks_or_widens() -> None:
    j = joint(lower=-0.5, upper=1.5)
    assert j.soft_limits() == (-0.5, 1.5)
    assert j.soft_limits(1.0, 0.1) == pytest.approx((-0.4, 1.4))
    assert j.soft_limits(1.0, -0.1) == pytest.approx((-0.6, 1.6))
    assert j.soft_limits(0.5, 0.1) == pytest.approx((0.1, 0.9))


@pytest.mark.parametrize(("factor", "margin"), [(0.0, 0.0), (-0.5, 0.0), (math.nan, 0.0), (1.0, 1.0), (0.1, 0.2)])
def test_soft_limits_invalid_or_empty(factor: float, margin: float) -> None:
    with pytest.raises(BfcError):
        joint().soft_limits(factor, margin)


def test_soft_limits_unlimited_joint_raises() -> None:
    with pytest.raises(BfcError, match="no position limits"):
        joint(lower=None, upper=None).soft_limits(0.9)


@given(
    lower=st.floats(-10, 10, allow_nan=False),
    width=st.floats(1e-3, 10, allow_nan=False),
    factor=st.floats(1e-3, 1.0, exclude_min=False),
)
def test_soft_limits_property_inside_and_centred(lower: float, width: float, factor: float) -> None:
    upper = lower + width
    lo, hi = joint(lower=lower, upper=upper).soft_limits(factor)
    assert lower <= lo < hi <= upper
    assert (lo + hi) / 2 == pytest.approx((lower + upper) / 2, abs=1e-9)
    assert hi - lo == pytest.approx(factor * (upper - lower), rel=1e-9, abs=1e-12)


def test_nominal_inside() -> None:
    assert joint(nominal=0.0).nominal_inside is True
    assert joint(nominal=1.0).nominal_inside is True  # inclusive
    assert joint(lower=0.52, upper=1.22, nominal=0.0).nominal_inside is False
    assert joint(lower=None, upper=None).nominal_inside is None


def test_to_dict_is_json_ready() -> None:
    d = joint().to_dict()
    json.dumps(d)
    for key in ("name", "type", "lower", "upper", "limited", "velocity", "effort", "nominal", "nominal_inside"):
        assert key in d


@pytest.fixture
def quadruped() -> RobotDescription:
    names = [f"{leg}_{part}_joint" for leg in ("FR", "FL", "RR", "RL") for part in ("hip", "thigh", "calf")]
    return RobotDescription("go1.urdf", "urdf", tuple(joint(n) for n in names), "URDF zero pose")


def test_select_all_glob_and_names(quadruped: RobotDescription) -> None:
    assert quadruped.select("all") == quadruped.joints
    thighs = quadruped.select("*_thigh_joint")
    assert [j.name for j in thighs] == ["FR_thigh_joint", "FL_thigh_joint", "RR_thigh_joint", "RL_thigh_joint"]
    # model order, no duplicates, whatever the pattern order
    picked = quadruped.select(["RL_calf_joint", "FR_*", "FR_hip_joint"])
    assert [j.name for j in picked] == ["FR_hip_joint", "FR_thigh_joint", "FR_calf_joint", "RL_calf_joint"]


def test_select_unknown_pattern_names_it_and_lists_joints(quadruped: RobotDescription) -> None:
    with pytest.raises(BfcError) as err:
        quadruped.select(["FR_*", "*_knee"])
    message = str(err.value)
    assert "'*_knee'" in message
    assert "FR_hip_joint" in message and "RL_calf_joint" in message
    assert err.value.fix


def test_joint_lookup(quadruped: RobotDescription) -> None:
    assert quadruped.joint("FL_calf_joint").name == "FL_calf_joint"
    with pytest.raises(BfcError, match="FR_hip_joint"):
        quadruped.joint("FL_knee")


def test_limited_joints() -> None:
    desc = RobotDescription("x", "gym", (joint("root", None, None), joint("a")), "qpos0")
    assert [j.name for j in desc.limited_joints] == ["a"]
