"""The JSON Schema of a spec file (``bfc schema``), generated from the same models that validate it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from bfc.spec import spec_json_schema

REPO = Path(__file__).resolve().parents[2]
BUNDLED = sorted((REPO / "specs").rglob("*.yaml"))  # specs/walkers/ppo/ too


@pytest.fixture(scope="module")
def schema() -> dict[str, Any]:
    return spec_json_schema()


def resolve_ref(schema: dict[str, Any], node: dict[str, Any]) -> dict[str, Any]:
    ref = node.get("$ref")
    if ref is None:
        return node
    assert ref.startswith("#/$defs/")
    return schema["$defs"][ref.removeprefix("#/$defs/")]


def test_schema_is_a_json_object(schema: dict[str, Any]) -> None:
    assert isinstance(schema, dict)
    assert json.loads(json.dumps(schema)) == schema
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["title"] == "bfc spec"
    assert schema["type"] == "object"


def test_schema_top_level_properties(schema: dict[str, Any]) -> None:
    props = schema["properties"]
    for key in ("env", "robot", "barriers", "keyframe", "scale_by_dt", "trainer"):
        assert key in props
    assert set(schema["required"]) == {"env", "barriers"}
    assert schema["additionalProperties"] is False


def test_every_property_is_described(schema: dict[str, Any]) -> None:
    for name, definition in [("Spec", schema), *schema["$defs"].items()]:
        for key, prop in definition.get("properties", {}).items():
            assert prop.get("description"), f"{name}.{key} has no description"


def test_barrier_union_is_discriminated_on_type(schema: dict[str, Any]) -> None:
    items = schema["properties"]["barriers"]["items"]
    assert items["discriminator"]["propertyName"] == "type"
    assert set(items["discriminator"]["mapping"]) == {"quadratic", "exponential", "custom"}
    consts = set()
    for branch in items["oneOf"]:
        type_prop = resolve_ref(schema, branch)["properties"]["type"]
        consts.add(type_prop.get("const", (type_prop.get("enum") or [None])[0]))
    assert consts == {"quadratic", "exponential", "custom"}


def test_bounds_shows_alias_from(schema: dict[str, Any]) -> None:
    bounds = schema["$defs"]["BoundsFromRobot"]
    assert "from" in bounds["properties"]
    assert "from_" not in bounds["properties"]
    assert bounds["required"] == ["from"]
    assert "from_" not in json.dumps(schema)


def test_deltas_have_exclusive_minimum(schema: dict[str, Any]) -> None:
    assert schema["$defs"]["QuadraticDelta"]["properties"]["a"]["exclusiveMinimum"] == 0
    assert set(schema["$defs"]["ExponentialDelta"]["required"]) == {"a", "b"}


def test_schema_is_a_valid_json_schema(schema: dict[str, Any]) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.validators.validator_for(schema).check_schema(schema)


def test_schema_accepts_the_env_string_shorthand(schema: dict[str, Any]) -> None:
    # The models accept `env: CartPole-v1` (Spec._env_from_string); the schema must say so too, or editors
    # flag every bundled spec as invalid.
    jsonschema = pytest.importorskip("jsonschema")
    spec = {
        "env": "CartPole-v1",
        "barriers": [{"name": "p", "type": "quadratic", "indices": [2], "bounds": [[-1, 1]], "delta": {"a": 1}}],
    }
    jsonschema.validate(spec, schema)


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.relative_to(REPO / "specs").as_posix())
def test_bundled_spec_validates_against_schema(schema: dict[str, Any], path: Path) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    validator = jsonschema.validators.validator_for(schema)(schema)
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in validator.iter_errors(yaml.safe_load(path.read_text()))]
    assert not errors


def test_schema_rejects_what_the_models_reject(schema: dict[str, Any]) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    barrier = {"name": "p", "type": "quadratic", "indices": [2], "bounds": [[-1, 1]], "delta": {"a": 1}}
    validator = jsonschema.validators.validator_for(schema)(schema)
    good = {"env": {"id": "CartPole-v1"}, "barriers": [barrier]}
    assert validator.is_valid(good)
    assert not validator.is_valid({**good, "colour": "red"})
    assert not validator.is_valid({**good, "barriers": [{**barrier, "delta": {"a": 0}}]})
    assert not validator.is_valid({**good, "barriers": [{**barrier, "type": "linear"}]})
    assert not validator.is_valid({**good, "barriers": []})
