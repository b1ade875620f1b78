"""Joint limits from a URDF file (parsed with yourdfpy; meshes are never loaded)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from bfc.errors import BfcError
from bfc.robot.joints import JointLimits, RobotDescription
from bfc.robot.xml import ParseError, parse_root

__all__ = ["load_urdf"]

_MOVABLE = ("revolute", "prismatic", "continuous")
_SKIPPED = ("fixed", "floating", "planar")
_FIX = "check that the file is a valid URDF (<robot name=...> with <link> and <joint> elements)"


def _check_xml(path: Path) -> None:
    """Parse strictly first: yourdfpy silently recovers from malformed XML."""
    try:
        root = parse_root(path)
    except ParseError as exc:
        raise BfcError(f"URDF is not well-formed XML: {exc}", file=path, fix=_FIX) from None
    except OSError as exc:
        raise BfcError(
            f"cannot read URDF: {exc.strerror or exc}", file=path, fix="check the path and permissions"
        ) from None
    if root.tag != "robot":
        raise BfcError(f"not a URDF: the root element is <{root.tag}>, expected <robot>", file=path, fix=_FIX)
    if "name" not in root.attrib:
        raise BfcError("URDF <robot> element has no 'name' attribute", file=path, fix=_FIX)


def _as_float(value: Any, path: Path, joint: str, attr: str) -> float | None:  # noqa: ANN401 - parser output
    if value is None:
        return None
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise BfcError(
            f"joint '{joint}' has a non-numeric <limit {attr}>: {value!r}", file=path, fix="write a number"
        ) from None
    if math.isnan(out):
        raise BfcError(f"joint '{joint}' has <limit {attr}> = NaN", file=path, fix="write a number")
    return out


def load_urdf(path: str | Path) -> RobotDescription:
    """Read the movable joints of a URDF file.

    ``revolute`` and ``prismatic`` joints are limited (a missing ``lower``/``upper`` is 0, as the URDF spec
    says); ``continuous`` joints are unlimited; ``fixed``, ``floating`` and ``planar`` joints are skipped.
    Velocity and effort come from ``<limit velocity=... effort=...>``. The nominal pose is the zero pose.

    URDF has no ``qpos``/``qvel`` addresses: ``qpos_address`` and ``qvel_address`` are the joint's index
    among the movable joints, in file order.

    Args:
        path: The URDF file.

    Returns:
        The robot description, ``kind="urdf"``.

    Raises:
        BfcError: If the file is missing, not well-formed XML, not a URDF, or has invalid joint limits.
    """
    import yourdfpy

    source = str(path)
    path = Path(path)
    if not path.is_file():
        raise BfcError(
            "URDF file not found", file=source, fix="check the path (relative paths are relative to the spec)"
        )
    _check_xml(path)
    try:
        urdf = yourdfpy.URDF.load(
            str(path),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy raises bare KeyError/AttributeError on incomplete elements
        raise BfcError(f"cannot parse URDF ({type(exc).__name__}: {exc})", file=path, fix=_FIX) from None

    joints: list[JointLimits] = []
    seen: set[str] = set()
    for joint in urdf.robot.joints:
        jtype = joint.type
        if jtype in _SKIPPED:
            continue
        if jtype not in _MOVABLE:
            raise BfcError(
                f"joint '{joint.name}' has unknown type {jtype!r}",
                file=path,
                fix="use one of revolute, continuous, prismatic, fixed, floating, planar",
            )
        if joint.name in seen:
            raise BfcError(f"joint name '{joint.name}' appears twice", file=path, fix="give every joint a unique name")
        seen.add(joint.name)
        limit = joint.limit
        velocity = _as_float(limit.velocity, path, joint.name, "velocity") if limit else None
        effort = _as_float(limit.effort, path, joint.name, "effort") if limit else None
        lower = upper = None
        if jtype != "continuous":
            if limit is None:
                raise BfcError(
                    f"{jtype} joint '{joint.name}' has no <limit> element",
                    file=path,
                    fix="add <limit lower=... upper=... effort=... velocity=...> or make it continuous",
                )
            lower = _as_float(limit.lower, path, joint.name, "lower")
            upper = _as_float(limit.upper, path, joint.name, "upper")
            lower = 0.0 if lower is None else lower
            upper = 0.0 if upper is None else upper
            if lower > upper:
                raise BfcError(
                    f"joint '{joint.name}' has lower limit {lower:g} above upper limit {upper:g}",
                    file=path,
                    fix="swap the limits",
                )
        index = len(joints)
        joints.append(
            JointLimits(
                name=joint.name,
                type=jtype,
                lower=lower,
                upper=upper,
                limited=jtype != "continuous",
                velocity=velocity,
                effort=effort,
                nominal=0.0,
                qpos_address=index,
                qvel_address=index,
                raw_lower=lower,
                raw_upper=upper,
                raw_unit="m" if jtype == "prismatic" else "rad",
            )
        )
    return RobotDescription(source=source, kind="urdf", joints=tuple(joints), nominal_source="URDF zero pose")
