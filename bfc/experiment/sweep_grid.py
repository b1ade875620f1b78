"""The grid of ``bfc sweep``: ``--param KEY=V1,V2`` parsing, the points, their names, and each point's spec."""

from __future__ import annotations

import hashlib
import itertools
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from bfc.barrier.kernels import kernel_defs
from bfc.errors import BfcError
from bfc.spec.load import LoadedSpec, parse_spec
from bfc.spec.models import BARRIER_TYPES, CUSTOM_TYPE

__all__ = [
    "CHOICES",
    "PARAM_KEYS",
    "Value",
    "format_value",
    "grid_points",
    "param_items",
    "parse_param",
    "point_name",
    "point_spec",
    "value_order",
]

Value = float | str
"""A grid value: a number, or one of a key's :data:`CHOICES` (``hdot=difference``, ``weight=auto``)."""

_APPLIES_TO = {
    key: {kernel.name for kernel in kernel_defs() if key in kernel.sweep_keys}
    for some in kernel_defs()
    for key in some.sweep_keys
}
"""The keys of the kernels' own fields (``delta.a``, ``max_excess``), each with the barrier types that have it (the
other keys exist in every type)."""
PARAM_KEYS = (
    *(key for key in _APPLIES_TO if key.startswith("delta.")),
    "gamma",
    "weight",
    "bounds.soft_factor",
    "bounds.margin",
    *(key for key in _APPLIES_TO if not key.startswith("delta.")),
    "max_rate",
    "hdot",
)
"""Keys a ``--param`` may set in every barrier (or, prefixed ``barriers.<i>.``, in one); also ``params.<name>``."""

CHOICES: dict[str, tuple[str, ...]] = {
    "hdot": ("analytic", "finite_difference", "difference", "none"),
    "weight": ("auto",),
}
"""Words a key takes besides numbers; ``hdot`` takes only these (the spec's own values for the field)."""
_WORDS_ONLY = {"hdot"}


_KEY = re.compile(r"^(?:barriers\.(?P<index>\d+)\.)?(?P<sub>[A-Za-z_][A-Za-z0-9_.]*)$")
_CUSTOM_PARAM = re.compile(r"^params\.[A-Za-z_][A-Za-z0-9_]*$")
_UNSAFE = re.compile(r"[^A-Za-z0-9._=,+-]")
_MAX_NAME = 120
_KEY_FIX = f"write KEY=V1,V2,... with KEY one of {', '.join(PARAM_KEYS)} (or params.NAME), optionally barriers.<i>.KEY"


# --------------------------------------------------------------------------------------------------- the grid


def _split_key(key: str) -> tuple[int | None, str]:
    match = _KEY.match(key)
    if match is None:
        raise BfcError(f"unknown sweep parameter {key!r}", field="--param", fix=_KEY_FIX)
    sub = match.group("sub")
    if sub not in PARAM_KEYS and not _CUSTOM_PARAM.match(sub):
        raise BfcError(f"unknown sweep parameter {key!r}", field="--param", fix=_KEY_FIX)
    index = match.group("index")
    return (int(index) if index is not None else None), sub


def parse_param(text: str) -> tuple[str, list[Value]]:
    """Read one ``--param``: ``"delta.a=0.01,0.1,1"`` -> ``("delta.a", [0.01, 0.1, 1.0])``.

    Keys are paths inside each barrier entry of the spec (see :data:`PARAM_KEYS`); ``barriers.<i>.KEY``
    sets the field in barrier ``i`` only. ``hdot`` takes its words (``hdot=analytic,difference``) and
    ``weight`` numbers or ``auto`` (:data:`CHOICES`).

    Args:
        text: ``KEY=V1,V2,...``.

    Returns:
        The key and its distinct values (finite numbers, or words of :data:`CHOICES`) in the order written.

    Raises:
        BfcError: Bad syntax, unknown key, or values that are not distinct finite numbers or the key's words
            (field ``--param``).
    """
    key, sep, values_text = text.partition("=")
    key = key.strip()
    if not sep or not key or not values_text.strip():
        raise BfcError(f"cannot read sweep parameter {text!r}", field="--param", fix="write e.g. delta.a=0.01,0.1,1")
    values = [_parse_value(key, part.strip()) for part in values_text.split(",")]
    return key, _distinct(key, values)


def _parse_value(key: str, text: str) -> Value:
    sub = _split_key(key)[1]
    words = CHOICES.get(sub, ())
    if text in words:
        return text
    if sub in _WORDS_ONLY:
        raise BfcError(
            f"value {text!r} of sweep parameter {key!r} is not one of {', '.join(words)}",
            field="--param",
            fix=f"write e.g. {key}={','.join(words[:2])}",
        )
    try:
        value = float(text)
    except ValueError as e:
        also = f" or {' / '.join(words)}" if words else ""
        raise BfcError(
            f"value {text!r} of sweep parameter {key!r} is not a number{also}",
            field="--param",
            fix="write numbers separated by commas, e.g. delta.b=1,5,10" + (f", or {words[0]}" if words else ""),
        ) from e
    if not math.isfinite(value):
        raise BfcError(f"value {text!r} of {key!r} is not finite", field="--param", fix="give finite values")
    return value


def _distinct(key: str, values: list[Value]) -> list[Value]:
    if len(set(values)) != len(values):
        raise BfcError(f"sweep parameter {key!r} repeats a value", field="--param", fix="give each value once")
    return values


def value_order(value: Value) -> tuple[int, float, str]:
    """Sort key of grid values: numbers ascending, then words (``auto`` after every weight)."""
    return (1, 0.0, value) if isinstance(value, str) else (0, float(value), "")


def param_items(params: Mapping[str, Sequence[Value]] | Sequence[tuple[str, Sequence[Value]] | str]) -> list:
    """``(key, values)`` pairs from a mapping, pairs, or ``KEY=V1,V2`` strings, in order."""
    items = list(params.items()) if isinstance(params, Mapping) else list(params)
    items = [
        parse_param(item) if isinstance(item, str) else (item[0], [_parse_value(item[0], str(v)) for v in item[1]])
        for item in items
    ]
    keys = [key for key, _ in items]
    repeated = sorted({k for k in keys if keys.count(k) > 1})
    if repeated:
        raise BfcError(f"sweep parameter {repeated[0]!r} given twice", field="--param", fix="give each key once")
    for key, values in items:
        if not values:
            raise BfcError(f"sweep parameter {key!r} has no values", field="--param", fix="give at least one value")
        _distinct(key, values)
    return items


def grid_points(
    params: Mapping[str, Sequence[Value]] | Sequence[tuple[str, Sequence[Value]] | str],
) -> list[dict[str, Value]]:
    """The cartesian product of the parameters' values; the first parameter varies slowest.

    >>> grid_points([("delta.a", [0.1, 1.0]), ("delta.b", [5.0, 20.0])])  # doctest: +NORMALIZE_WHITESPACE
    [{'delta.a': 0.1, 'delta.b': 5.0}, {'delta.a': 0.1, 'delta.b': 20.0},
     {'delta.a': 1.0, 'delta.b': 5.0}, {'delta.a': 1.0, 'delta.b': 20.0}]

    Args:
        params: ``(key, values)`` pairs (or a mapping, or ``KEY=V1,...`` strings), in the order given.

    Returns:
        One ``{key: value}`` dict per point.

    Raises:
        BfcError: A key is unknown, repeated, or has no values.
    """
    items = param_items(params)
    keys = [key for key, _ in items]
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(values for _, values in items))]


def format_value(value: Value) -> str:
    """A parameter value as the grid names it (numbers to 12 significant digits, words as they are)."""
    return value if isinstance(value, str) else f"{value:.12g}"


def point_name(point: Mapping[str, Value]) -> str:
    """A filesystem-safe name of a point: ``delta.a=0.1,delta.b=5``.

    >>> point_name({"delta.a": 0.1, "delta.b": 5.0})
    'delta.a=0.1,delta.b=5'
    """
    name = _UNSAFE.sub("_", ",".join(f"{key}={format_value(value)}" for key, value in point.items())) or "spec"
    if len(name) > _MAX_NAME:
        digest = hashlib.sha1(name.encode()).hexdigest()[:10]
        name = f"{name[: _MAX_NAME - 11]}_{digest}"
    return name


# --------------------------------------------------------------------------------------------- one point's spec


def _set_field(barrier: dict[str, Any], sub: str, value: Value, key: str, index: int) -> None:
    kind = barrier.get("type")
    allowed = {CUSTOM_TYPE} if sub.startswith("params.") else _APPLIES_TO.get(sub)
    if allowed is not None and kind in BARRIER_TYPES and kind not in allowed:
        raise BfcError(
            f"--param {key}: barrier {index} ({barrier.get('name')!r}) is {kind}, which has no {sub}",
            field="--param",
            fix=f"target {' or '.join(sorted(allowed))} barriers with barriers.<i>.{sub}, or drop {sub}",
        )
    parts = sub.split(".")
    if parts[0] == "bounds" and not isinstance(barrier.get("bounds"), dict):
        raise BfcError(
            f"--param {key}: barrier {index} ({barrier.get('name')!r}) has explicit bounds; "
            f"{sub} applies only to bounds: {{from: robot}}",
            field="--param",
            fix=f"target other barriers with barriers.<i>.{sub}, or sweep delta / gamma / weight instead",
        )
    node = barrier
    for part in parts[:-1]:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise BfcError(
                f"--param {key}: barrier {index} has '{part}' that is not a mapping",
                field="--param",
                fix="write that field as a mapping in the spec",
            )
        node = child
    node[parts[-1]] = value


def _offending_keys(field: str | None, point: Mapping[str, Value]) -> list[str]:
    """The point's keys that a spec error at ``field`` (``barriers.0.delta.b``) is about."""
    if field:
        match = re.match(r"^barriers\.(\d+)\.(.+)$", field)
        if match:
            index, sub = int(match.group(1)), match.group(2)
            found = [k for k in point if _split_key(k)[1] == sub and _split_key(k)[0] in {None, index}]
            if found:
                return found
    return list(point)


def _unshare(value: Any) -> Any:  # raw YAML
    """A copy in which no two places share a dict or list (YAML anchors and aliases load as shared objects)."""
    if isinstance(value, dict):
        return {key: _unshare(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_unshare(item) for item in value]
    return value


def _absolute_robot(raw: dict[str, Any], base_dir: Path) -> None:
    from bfc.robot.source import MJCF_SUFFIXES, URDF_SUFFIXES, resolve_robot_path

    robot = raw.get("robot")
    if not isinstance(robot, str) or robot == "env":
        return
    path = resolve_robot_path(robot, base_dir)
    if Path(robot).suffix.lower() in URDF_SUFFIXES | MJCF_SUFFIXES or path.is_file():
        raw["robot"] = str(path.resolve())


def point_spec(loaded: LoadedSpec, point: Mapping[str, Value]) -> LoadedSpec:
    """The spec with the point's values set, validated, as text ready to be written anywhere.

    Untargeted keys are set in every barrier first, then ``barriers.<i>.`` keys in their barrier. A relative
    robot file path is made absolute (it was relative to the original spec's folder).

    Args:
        loaded: The spec swept over.
        point: ``{key: value}`` (one of :func:`grid_points`).

    Returns:
        The point's spec; its text is a YAML dump starting with a comment naming the point.

    Raises:
        BfcError: A key is unknown or targets a missing barrier, or a value makes the spec invalid (field
            ``--param``, naming the parameter; e.g. ``delta.b`` on a quadratic barrier, or ``gamma=0``).
    """
    raw = _unshare(yaml.safe_load(loaded.text))
    barriers = raw.get("barriers") if isinstance(raw, dict) else None
    if not isinstance(barriers, list):
        raise BfcError("the spec has no list of barriers to sweep", file=loaded.path, field="barriers")
    keyed = [(key, *_split_key(key), value) for key, value in point.items()]
    for key, index, sub, value in sorted(keyed, key=lambda item: item[1] is not None):
        if index is not None and index >= len(barriers):
            raise BfcError(
                f"--param {key}: the spec has {len(barriers)} barrier(s), no barrier {index}",
                field="--param",
                fix="use barriers.0" if len(barriers) == 1 else f"use barriers.0 to barriers.{len(barriers) - 1}",
            )
        for i in range(len(barriers)) if index is None else [index]:
            _set_field(barriers[i], sub, value if isinstance(value, str) else float(value), key, i)
    _absolute_robot(raw, loaded.base_dir)
    name = point_name(point)
    try:
        spec = parse_spec(raw, file=loaded.path)
    except BfcError as e:
        keys = _offending_keys(e.field, point)
        shown = ", ".join(f"{k}={format_value(point[k])}" for k in keys)
        where = f" ({e.field})" if e.field else ""
        raise BfcError(
            f"--param {shown} makes the spec invalid{where}: {e.message}",
            file=loaded.path,
            field="--param",
            fix=f"{e.fix or 'see `bfc schema`'}; or drop that value from --param",
        ) from e
    source = loaded.path.name if loaded.path else "a spec"
    text = f"# sweep point {name} of {source}\n" + yaml.safe_dump(raw, sort_keys=False)
    return LoadedSpec(spec=spec, path=loaded.path, text=text)
