"""The spec language: pydantic models of the YAML a user writes, its loader and its JSON Schema."""

from __future__ import annotations

from bfc.spec.load import LoadedSpec, load_spec, parse_spec
from bfc.spec.models import (
    BarrierSpec,
    BoundsFromRobot,
    CustomBarrierSpec,
    EnvSpec,
    ExponentialBarrierSpec,
    QuadraticBarrierSpec,
    Spec,
)
from bfc.spec.schema import spec_json_schema

__all__ = [
    "BarrierSpec",
    "BoundsFromRobot",
    "CustomBarrierSpec",
    "EnvSpec",
    "ExponentialBarrierSpec",
    "LoadedSpec",
    "QuadraticBarrierSpec",
    "Spec",
    "load_spec",
    "parse_spec",
    "spec_json_schema",
]
