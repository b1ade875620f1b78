"""The spec models: what a valid spec is, what is rejected, and where the error message points."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import pytest
from pydantic import ValidationError

from bfc.errors import BfcSpecError
from bfc.spec import (
    BoundsFromRobot,
    CustomBarrierSpec,
    EnvSpec,
    ExponentialBarrierSpec,
    QuadraticBarrierSpec,
    Spec,
    load_spec,
    parse_spec,
)

REPO = Path(__file__).resolve().parents[2]
BUNDLED = sorted((REPO / "specs").rglob("*.yaml"))  # specs/walkers/ppo/ too

BARRIER: dict[str, Any] = {
    "name": "pole_angle",
    "type": "quadratic",
    "indices": [2],
    "velocity_indices": [3],
    "bounds": [[-0.2, 0.2]],
    "delta": {"a": 1.0},
}
ROBOT_BARRIER: dict[str, Any] = {
    "name": "joint_angles",
    "type": "exponential",
    "joints": "all",
    "bounds": {"from": "robot", "soft_factor": 0.9, "margin": 0.01},
    "delta": {"a": 0.1, "b": 10.0},
}


def spec_dict(*, top: dict[str, Any] | None = None, **barrier: Any) -> dict[str, Any]:
    """A valid CartPole spec with ``barrier`` keys overriding (None removes a key) and ``top`` keys added."""
    b = copy.deepcopy(BARRIER)
    for key, value in barrier.items():
        if value is None:
            b.pop(key, None)
        else:
            b[key] = value
    return {"env": "CartPole-v1", "barriers": [b], **(top or {})}


def robot_spec_dict(**bounds: Any) -> dict[str, Any]:
    b = copy.deepcopy(ROBOT_BARRIER)
    b["bounds"].update(bounds)
    return {"env": "HalfCheetah-v5", "robot": "env", "barriers": [b]}


def spec_error(raw: Any) -> BfcSpecError:
    with pytest.raises(BfcSpecError) as info:
        parse_spec(raw, file="spec.yaml")
    return info.value


def assert_points_at(error: BfcSpecError, field: str, *words: str) -> None:
    text = error.paragraph()
    assert error.field == field, text
    assert f"field '{field}'" in text
    assert text.startswith("spec.yaml, ")
    assert "Fix: " in text
    for word in words:
        assert word in text, text


# --- valid specs ------------------------------------------------------------------------------------------------


def test_bundled_specs_exist() -> None:
    assert len(BUNDLED) >= 12


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.relative_to(REPO / "specs").as_posix())
def test_bundled_spec_parses(path: Path) -> None:
    loaded = load_spec(path)
    spec = loaded.spec
    assert isinstance(spec, Spec)
    assert spec.barriers
    # Go1 "vanilla" specs carry the exponential barrier with shaping off (it is still computed and logged).
    expected = ExponentialBarrierSpec if "exp" in path.stem or "vanilla" in path.stem else QuadraticBarrierSpec
    assert all(isinstance(b, expected) for b in spec.barriers)
    assert spec.shaping is ("vanilla" not in path.stem)
    assert spec.env.id.endswith(("-v1", "-v5")) or spec.env.id.startswith("bfc/")


def test_minimal_spec_gets_the_documented_defaults() -> None:
    spec = parse_spec(spec_dict())
    b = spec.barriers[0]
    assert (b.gamma, b.weight, b.hdot, b.nominal_check, b.max_rate) == (1.0, 1.0, "analytic", "error", 1.0e4)
    assert b.max_excess == 10.0
    assert spec.robot is None and spec.keyframe is None and spec.trainer is None
    assert spec.scale_by_dt is False
    assert spec.env == EnvSpec(id="CartPole-v1", kwargs={}, num_envs=1, dt=None)


def test_env_string_shorthand_equals_mapping() -> None:
    short = parse_spec(spec_dict())
    long = parse_spec({**spec_dict(), "env": {"id": "CartPole-v1"}})
    assert short.env == long.env == EnvSpec(id="CartPole-v1")
    assert short == long


def test_env_mapping_fields() -> None:
    spec = parse_spec({**spec_dict(), "env": {"id": "CartPole-v1", "kwargs": {"render_mode": None}, "dt": 0.05}})
    assert spec.env.kwargs == {"render_mode": None}
    assert spec.env.dt == 0.05


def test_bounds_from_robot() -> None:
    spec = parse_spec(robot_spec_dict())
    bounds = spec.barriers[0].bounds
    assert isinstance(bounds, BoundsFromRobot)
    assert bounds.from_ == "robot"
    assert bounds.soft_factor == 0.9
    assert bounds.margin == 0.01
    assert bounds.model_dump(by_alias=True) == {"from": "robot", "soft_factor": 0.9, "margin": 0.01}


def test_bounds_from_robot_defaults() -> None:
    raw = robot_spec_dict()
    raw["barriers"][0]["bounds"] = {"from": "robot"}
    bounds = parse_spec(raw).barriers[0].bounds
    assert (bounds.soft_factor, bounds.margin) == (1.0, 0.0)


def test_explicit_bounds_are_pairs() -> None:
    spec = parse_spec(spec_dict(indices=[0, 2], velocity_indices=[1, 3], bounds=[[-1, 1], [-0.2, 0.2]]))
    assert spec.barriers[0].bounds == [(-1.0, 1.0), (-0.2, 0.2)]


def test_custom_barrier() -> None:
    raw = spec_dict(type="custom", delta=None)
    raw["barriers"][0] |= {"kernel": "quadratic", "params": {"a": 2.0}}
    b = parse_spec(raw).barriers[0]
    assert isinstance(b, CustomBarrierSpec)
    assert b.params == {"a": 2.0}


# --- extra="forbid" ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("raw", "field"),
    [
        pytest.param({**spec_dict(), "colour": "red"}, "colour", id="top"),
        pytest.param({**spec_dict(), "env": {"id": "CartPole-v1", "colour": "red"}}, "env.colour", id="env"),
        pytest.param(spec_dict(colour="red"), "barriers.0.colour", id="barrier"),
        pytest.param(spec_dict(delta={"a": 1.0, "colour": "red"}), "barriers.0.delta.colour", id="delta"),
    ],
)
def test_unknown_key_rejected(raw: dict[str, Any], field: str) -> None:
    assert_points_at(spec_error(raw), field, "Extra inputs are not permitted", "remove that key")


def test_unknown_key_in_bounds_rejected() -> None:
    raw = robot_spec_dict(colour="red")
    assert_points_at(spec_error(raw), "barriers.0.bounds.colour", "Extra inputs are not permitted")


def test_unknown_key_rejected_by_the_model_itself() -> None:
    with pytest.raises(ValidationError, match="extra_forbidden|Extra inputs"):
        EnvSpec.model_validate({"id": "CartPole-v1", "idd": "x"})


# --- frozen -----------------------------------------------------------------------------------------------------


def test_models_are_frozen() -> None:
    spec = parse_spec(robot_spec_dict())
    with pytest.raises(ValidationError, match="frozen"):
        spec.robot = "other.urdf"  # type: ignore[misc]
    with pytest.raises(ValidationError, match="frozen"):
        spec.env.id = "Hopper-v5"  # type: ignore[misc]
    with pytest.raises(ValidationError, match="frozen"):
        spec.barriers[0].gamma = 2.0  # type: ignore[misc]
    with pytest.raises(ValidationError, match="frozen"):
        spec.barriers[0].delta.a = 2.0  # type: ignore[misc]
    with pytest.raises(ValidationError, match="frozen"):
        spec.barriers[0].bounds.margin = 0.5  # type: ignore[union-attr,misc]
    assert spec.barriers[0].gamma == 1.0


# --- the discriminated union on `type` ----------------------------------------------------------------------------


def test_quadratic_needs_only_a() -> None:
    assert parse_spec(spec_dict(delta={"a": 0.5})).barriers[0].delta.a == 0.5


def test_quadratic_rejects_b() -> None:
    assert_points_at(spec_error(spec_dict(delta={"a": 1.0, "b": 2.0})), "barriers.0.delta.b", "Extra inputs")


def test_exponential_needs_a_and_b() -> None:
    b = parse_spec(spec_dict(type="exponential", delta={"a": 1.0, "b": 20.0})).barriers[0]
    assert isinstance(b, ExponentialBarrierSpec)
    assert (b.delta.a, b.delta.b, b.max_exponent) == (1.0, 20.0, 30.0)
    assert_points_at(spec_error(spec_dict(type="exponential", delta={"a": 1.0})), "barriers.0.delta.b", "required")
    assert_points_at(spec_error(spec_dict(type="exponential", delta={"b": 1.0})), "barriers.0.delta.a", "required")


def test_unknown_type_lists_the_choices() -> None:
    error = spec_error(spec_dict(type="linear"))
    assert_points_at(error, "barriers.0", "'linear'", "quadratic", "exponential", "custom")


def test_missing_type_is_reported() -> None:
    error = spec_error(spec_dict(type=None))
    assert_points_at(error, "barriers.0", "'type'", "quadratic, exponential or custom")


def test_branch_names_never_appear_in_field_paths() -> None:
    error = spec_error(spec_dict(type="exponential", delta={"a": -1.0, "b": 1.0}))
    assert error.field == "barriers.0.delta.a"
    assert "exponential" not in (error.field or "")
    assert "ExponentialBarrierSpec" not in error.paragraph()


# --- numeric ranges -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("value", [0.0, -1.0, -1e-12, math.nan])
def test_delta_a_must_be_positive(value: float) -> None:
    expected = "finite number" if math.isnan(value) else "greater than 0"
    assert_points_at(spec_error(spec_dict(delta={"a": value})), "barriers.0.delta.a", expected)


@pytest.mark.parametrize("value", [0.0, -20.0])
def test_delta_b_must_be_positive(value: float) -> None:
    raw = spec_dict(type="exponential", delta={"a": 1.0, "b": value})
    assert_points_at(spec_error(raw), "barriers.0.delta.b", "greater than 0")


@pytest.mark.parametrize("value", [0.0, -0.5])
def test_gamma_must_be_positive(value: float) -> None:
    assert_points_at(spec_error(spec_dict(gamma=value)), "barriers.0.gamma", "greater than 0", "allowed range")


def test_weight_may_be_zero_but_not_negative() -> None:
    assert parse_spec(spec_dict(weight=0.0)).barriers[0].weight == 0.0
    assert_points_at(spec_error(spec_dict(weight=-1.0)), "barriers.0.weight", "greater than or equal to 0")


@pytest.mark.parametrize("value", [0.0, 1.5])
def test_soft_factor_range(value: float) -> None:
    assert_points_at(spec_error(robot_spec_dict(soft_factor=value)), "barriers.0.bounds.soft_factor")


def test_max_exponent_is_capped() -> None:
    raw = spec_dict(type="exponential", delta={"a": 1.0, "b": 1.0}, max_exponent=100.0)
    assert_points_at(spec_error(raw), "barriers.0.max_exponent", "less than or equal to 80")


@pytest.mark.parametrize(("field", "value"), [("dt", 0.0), ("dt", -0.02), ("num_envs", 0)])
def test_env_numbers(field: str, value: float) -> None:
    raw = {**spec_dict(), "env": {"id": "CartPole-v1", field: value}}
    assert_points_at(spec_error(raw), f"env.{field}")


@pytest.mark.parametrize("pair", [[0.2, -0.2], [0.2, 0.2], [math.nan, 1.0]], ids=["reversed", "equal", "nan"])
def test_bounds_min_must_be_below_max(pair: list[float]) -> None:
    error = spec_error(spec_dict(bounds=[pair]))
    assert (error.field or "").startswith("barriers.0.bounds"), error.paragraph()
    if math.isnan(pair[0]):
        assert "finite number" in error.paragraph()
    else:
        assert "bounds[0]" in error.paragraph()
        assert "min must be smaller than max" in error.paragraph()
        assert "Fix: swap or widen" in error.paragraph()


def test_bounds_pair_must_have_two_numbers() -> None:
    assert_points_at(spec_error(spec_dict(bounds=[[1.0, 2.0, 3.0]])), "barriers.0.bounds.0")
    assert_points_at(spec_error(spec_dict(bounds="wide")), "barriers.0.bounds")


# --- state selection ----------------------------------------------------------------------------------------------


def test_joints_and_indices_both_rejected() -> None:
    raw = spec_dict(joints="all", top={"robot": "env"})
    error = spec_error(raw)
    assert error.field == "barriers.0.joints"
    assert "both of 'joints' and 'indices' given" in error.paragraph()


def test_joints_and_indices_neither_rejected() -> None:
    error = spec_error(spec_dict(indices=None, velocity_indices=None))
    assert error.field == "barriers.0.joints"
    assert "neither of 'joints' and 'indices' given" in error.paragraph()


def test_velocity_indices_length_mismatch() -> None:
    error = spec_error(spec_dict(indices=[0, 2], velocity_indices=[1], bounds=[[-1, 1]]))
    assert error.field == "barriers.0.velocity_indices"
    assert "1 entries but 'indices' has 2" in error.paragraph()


def test_velocity_indices_only_with_indices() -> None:
    raw = robot_spec_dict()
    raw["barriers"][0]["velocity_indices"] = [1]
    assert "'velocity_indices' goes with 'indices'" in spec_error(raw).paragraph()


def test_bounds_from_robot_needs_joints() -> None:
    raw = spec_dict(bounds={"from": "robot"}, top={"robot": "env"})
    error = spec_error(raw)
    assert error.field == "barriers.0.bounds"
    assert "needs 'joints'" in error.paragraph()


@pytest.mark.parametrize(
    ("indices", "words"),
    [([], "must not be empty"), ([-1], ">= 0"), ([2, 2], "distinct")],
    ids=["empty", "negative", "repeated"],
)
def test_index_lists_are_checked(indices: list[int], words: str) -> None:
    assert_points_at(spec_error(spec_dict(indices=indices, velocity_indices=None)), "barriers.0.indices", words)
    assert_points_at(spec_error(spec_dict(velocity_indices=indices or [])), "barriers.0.velocity_indices", words)


def test_index_must_be_an_integer() -> None:
    assert_points_at(spec_error(spec_dict(indices=[2.5])), "barriers.0.indices.0", "integer")


@pytest.mark.parametrize("name", ["", "1abc", "has space", "dot.ted"])
def test_barrier_name_pattern(name: str) -> None:
    assert_points_at(spec_error(spec_dict(name=name)), "barriers.0.name", "pattern")


# --- spec level ---------------------------------------------------------------------------------------------------


def test_duplicate_barrier_names() -> None:
    raw = spec_dict()
    raw["barriers"].append(copy.deepcopy(raw["barriers"][0]))
    error = spec_error(raw)
    assert "barrier names must be unique; repeated: pole_angle" in error.paragraph()
    assert "Fix: " in error.paragraph()


def test_joints_without_robot() -> None:
    raw = robot_spec_dict()
    del raw["robot"]
    assert "'robot' is not set" in spec_error(raw).paragraph()


def test_barriers_must_not_be_empty() -> None:
    assert_points_at(spec_error({"env": "CartPole-v1", "barriers": []}), "barriers", "at least 1")


@pytest.mark.parametrize("env", [5, None, ["CartPole-v1"]])
def test_env_wrong_type(env: Any) -> None:
    assert_points_at(spec_error({**spec_dict(), "env": env}), "env", "give a value of the expected type")


def test_missing_required_keys() -> None:
    assert_points_at(spec_error({"barriers": spec_dict()["barriers"]}), "env", "Field required", "add the key")
    assert_points_at(spec_error(spec_dict(delta=None)), "barriers.0.delta", "Field required")
    assert_points_at(spec_error(spec_dict(bounds=None)), "barriers.0.bounds", "Field required")


def test_literal_fields_list_their_values() -> None:
    assert_points_at(spec_error(spec_dict(hdot="exact")), "barriers.0.hdot", "'analytic'", "'finite_difference'")
    assert_points_at(spec_error(spec_dict(nominal_check="maybe")), "barriers.0.nominal_check", "'warn'")


def test_several_problems_are_reported_together() -> None:
    raw = spec_dict(delta={"a": -1.0}, gamma=0.0, colour="red")
    error = spec_error(raw)
    text = error.paragraph()
    assert error.field is None
    assert "3 problems" in text
    for field in ("barriers.0.delta.a", "barriers.0.gamma", "barriers.0.colour"):
        assert f"'{field}'" in text
    assert text.count("(fix: ") == 3
    assert "\n" not in text
