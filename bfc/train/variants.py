"""Variants of one spec for a fair comparison: the same env, seeds and budget; only the shaping differs.

- ``vanilla``: the spec as written with shaping off (the barrier is still computed and logged);
- ``quadratic`` / ``exponential``: every barrier's ``type`` swapped to that kernel, keeping ``delta.a``
  (``delta.b`` is kept when present and set to :data:`DEFAULT_B` when swapping from quadratic);
- ``spec``: the spec exactly as written (shaping as its ``shaping:`` field says, on by default).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import yaml

from bfc.errors import BfcError
from bfc.spec.load import LoadedSpec, parse_spec

__all__ = ["DEFAULT_B", "VARIANTS", "Variant", "make_variant"]

VARIANTS = ("vanilla", "quadratic", "exponential", "spec")
ALIASES = {"quad": "quadratic", "exp": "exponential"}
DEFAULT_B = 10.0
"""delta.b given to a barrier swapped from quadratic to exponential."""


@dataclass(frozen=True)
class Variant:
    """One arm of a comparison."""

    name: str
    """vanilla | quadratic | exponential | spec."""
    loaded: LoadedSpec
    """The spec this variant trains on."""
    shaping: bool
    """Whether the barrier reward is added."""


def make_variant(loaded: LoadedSpec, name: str) -> Variant:
    """Build the variant ``name`` of a spec.

    Raises:
        BfcError: Unknown variant name, or a custom kernel that cannot be swapped.
    """
    name = ALIASES.get(name, name)
    if name not in VARIANTS:
        raise BfcError(
            f"unknown variant {name!r}", field="--variants", fix=f"use some of {', '.join(VARIANTS)} (or quad, exp)"
        )
    if name in {"vanilla", "spec"}:
        return Variant(name=name, loaded=loaded, shaping=name == "spec" and loaded.spec.shaping)
    raw = copy.deepcopy(yaml.safe_load(loaded.text))
    for i, barrier in enumerate(raw["barriers"]):
        if barrier["type"] == "custom":
            raise BfcError(
                f"barrier {barrier['name']!r} uses a custom kernel; bfc cannot swap it to {name}",
                file=loaded.path,
                field=f"barriers.{i}.type",
                fix="compare with --variants vanilla,spec",
            )
        delta = barrier.get("delta", {})
        barrier["type"] = name
        if name == "quadratic":
            barrier["delta"] = {"a": delta["a"]}
            barrier.pop("max_exponent", None)
        else:
            barrier["delta"] = {"a": delta["a"], "b": delta.get("b", DEFAULT_B)}
            barrier.pop("max_excess", None)
    text = f"# variant '{name}' of {loaded.path.name if loaded.path else 'a spec'}\n" + yaml.safe_dump(
        raw, sort_keys=False
    )
    spec = parse_spec(raw, file=loaded.path)
    return Variant(name=name, loaded=LoadedSpec(spec=spec, path=loaded.path, text=text), shaping=True)
