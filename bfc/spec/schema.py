"""JSON Schema of a spec, generated from the same pydantic models that validate it."""

from __future__ import annotations

from typing import Any

from bfc.spec.models import Spec

__all__ = ["spec_json_schema"]


def spec_json_schema() -> dict[str, Any]:
    """Return the JSON Schema of a spec file (by alias, so ``bounds.from`` appears as written in YAML)."""
    schema = Spec.model_json_schema(by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "bfc spec"
    return schema
