"""Load a spec file: safe YAML, then pydantic validation, with one readable error for any problem."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from bfc.errors import BfcSpecError
from bfc.spec.models import Spec

__all__ = ["LoadedSpec", "load_spec", "override_section", "parse_spec", "validation_error_to_spec_error"]

_TYPE_FIX = "give a value of the expected type"
_DISCRIMINATOR_TAGS = {"quadratic", "exponential", "custom"}


@dataclass(frozen=True)
class LoadedSpec:
    """A validated spec with where it came from."""

    spec: Spec
    """The validated, frozen spec model."""
    path: Path | None
    """The spec file (None when parsed from a dict)."""
    text: str
    """The YAML exactly as written (copied into run directories)."""

    @property
    def base_dir(self) -> Path:
        """Directory that relative paths in the spec are resolved against."""
        return self.path.parent if self.path is not None else Path.cwd()


def load_spec(path: str | Path) -> LoadedSpec:
    """Read and validate a spec file.

    Args:
        path: Path of a YAML spec.

    Returns:
        The validated spec together with its path and text.

    Raises:
        BfcSpecError: The file is missing, is not valid YAML, or does not match the spec schema.
    """
    path = Path(path)
    if not path.is_file():
        raise BfcSpecError(
            "spec file not found" if not path.exists() else "spec path is not a file",
            file=path,
            fix="check the path; specs are YAML files such as specs/cartpole/quadratic.yaml",
        )
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise BfcSpecError(f"cannot read the spec ({e})", file=path, fix="give a readable UTF-8 YAML file") from e
    try:
        raw = yaml.safe_load(text)
    except RecursionError as e:
        raise BfcSpecError(
            "the YAML is nested too deeply to read", file=path, fix="flatten the file; a spec is a few levels deep"
        ) from e
    except yaml.constructor.ConstructorError as e:
        raise BfcSpecError(
            f"YAML tag not allowed ({e.problem})",
            file=path,
            fix="remove the !!tag; specs are plain data, read with a safe loader",
        ) from e
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise BfcSpecError(
            f"YAML syntax error{where}: {problem}",
            file=path,
            fix="correct the YAML syntax there (indentation, ':' after keys, matching brackets and quotes)",
        ) from e
    return LoadedSpec(spec=parse_spec(raw, file=path), path=path.resolve(), text=text)


def override_section(loaded: LoadedSpec, section: str, **fields: Any) -> LoadedSpec:  # noqa: ANN401 - YAML values
    """The spec with fields of one section (``env``, ``trainer``) replaced, as ``bfc train --backend warp`` does.

    The returned text is the new YAML (with a comment saying what changed), so a run directory's copy of the
    spec, its lock and its hash all say what actually ran.

    Example:
        >>> barrier = {"name": "x", "type": "quadratic", "indices": [0], "bounds": [[-1, 1]], "delta": {"a": 1}}
        >>> raw = {"env": "bfc/PointMass", "barriers": [barrier]}
        >>> loaded = LoadedSpec(spec=parse_spec(raw), path=None, text=yaml.safe_dump(raw))
        >>> override_section(loaded, "env", backend="warp").spec.env.backend
        'warp'
    """
    raw = yaml.safe_load(loaded.text)
    current = raw.get(section)
    if section == "env" and isinstance(current, str):
        current = {"id": current}  # the `env: CartPole-v1` shorthand
    raw[section] = dict(current or {}) | fields
    changed = ", ".join(f"{section}.{k}={v}" for k, v in fields.items())
    text = f"# {loaded.path.name if loaded.path else 'spec'} with {changed} (command line)\n" + yaml.safe_dump(
        raw, sort_keys=False
    )
    return LoadedSpec(spec=parse_spec(raw, file=loaded.path), path=loaded.path, text=text)


def parse_spec(raw: Any, file: str | Path | None = None) -> Spec:  # noqa: ANN401 - raw YAML
    """Validate already-parsed YAML (a dict) against the spec models.

    Raises:
        BfcSpecError: With every problem found, each with its field path and a fix.
    """
    if not isinstance(raw, dict):
        kind = "empty" if raw is None else f"a {type(raw).__name__}"
        raise BfcSpecError(
            f"the spec must be a mapping of keys (env, robot, barriers, ...), but the file is {kind}",
            file=file,
            fix="start from a bundled spec such as specs/cartpole/quadratic.yaml",
        )
    try:
        return Spec.model_validate(raw)
    except ValidationError as e:
        raise validation_error_to_spec_error(e, file) from e


def _field_path(loc: tuple[Any, ...]) -> str:
    parts = [str(p) for p in loc if not (isinstance(p, str) and p in _DISCRIMINATOR_TAGS)]
    # Pydantic names union branches ("list[tuple[float, float]]", "BoundsFromRobot"); they are not user keys.
    parts = [p for p in parts if not (p[:1].isupper() or "[" in p or p.startswith("function-"))]
    return ".".join(parts) or "(top level)"


def _fix_for(error: dict[str, Any]) -> str:
    kind = error["type"]
    ctx = error.get("ctx") or {}
    if kind == "extra_forbidden":
        return "remove that key or correct its spelling (`bfc schema` lists every allowed key)"
    if kind == "missing":
        return "add the key"
    if kind in {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}:
        return "use a number in the allowed range"
    if kind in {"union_tag_invalid", "union_tag_not_found"}:
        return "set 'type' to quadratic, exponential or custom"
    if kind == "literal_error":
        return f"use one of {ctx.get('expected', 'the allowed values')}"
    if kind.endswith("_parsing") or kind.endswith("_type"):
        return _TYPE_FIX
    return "see `bfc schema` for what this field accepts"


def validation_error_to_spec_error(error: ValidationError, file: str | Path | None) -> BfcSpecError:
    """Turn a pydantic error into one paragraph listing every problem (field path, what is wrong, fix)."""
    problems: dict[str, tuple[str, str]] = {}
    for item in error.errors(include_url=False):
        path = _field_path(tuple(item["loc"]))
        message = item["msg"].removeprefix("Value error, ")
        fix = _fix_for(item)
        if message.startswith("@"):  # a cross-field check naming its field: "@field: message | fix: text"
            field, _, message = message[1:].partition(": ")
            path = field if path == "(top level)" else f"{path}.{field}"
        message, _, given_fix = message.partition(" | fix: ")
        fix = given_fix or fix
        if not given_fix and "input" in item and item["type"] not in {"missing", "model_type", "dict_type"}:
            shown = repr(item["input"])
            if len(shown) <= 40:
                message = f"{message} (got {shown})"
        # Union branches repeat the same field; keep the first, most specific message per path.
        problems.setdefault(path, (message, fix))
    # A union (bounds: robot mapping | list of pairs) reports a type error for the branch the user did not mean;
    # drop it when the other branch gave a more specific error below the same path.
    problems = {
        path: problem
        for path, problem in problems.items()
        if not (problem[1] == _TYPE_FIX and any(other.startswith(path + ".") for other in problems if other != path))
    }
    if len(problems) == 1:
        ((path, (message, fix)),) = problems.items()
        return BfcSpecError(message, file=file, field=path, fix=fix)
    listing = "; ".join(f"'{p}': {m} (fix: {f})" for p, (m, f) in problems.items())
    return BfcSpecError(f"{len(problems)} problems: {listing}", file=file)
