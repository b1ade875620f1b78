"""Joint limits from a URDF file, read straight from its XML (defusedxml; meshes and links are never loaded).

bfc needs only each ``<joint>``'s name, type, ``<limit>`` and ``<mimic>``, so it reads them itself rather than
through yourdfpy: yourdfpy imports trimesh (and with it scipy and networkx, about 0.9 s) at module import,
silently recovers from malformed XML, and reports an incomplete element as a bare ``KeyError``. The rules are
the URDF specification's, as yourdfpy applies them: joints are the ``<joint>`` children of ``<robot>`` in file
order; a ``revolute``/``prismatic`` joint needs a ``<limit>``, whose missing ``lower``/``upper`` are 0; a
``<mimic>``'s ``multiplier`` defaults to 1 and ``offset`` to 0.
"""

from __future__ import annotations

import math
from pathlib import Path
from xml.etree.ElementTree import Element

from bfc.errors import BfcError
from bfc.robot.joints import JointLimits, Mimic, RobotDescription, SkippedJoint
from bfc.robot.xml import ParseError, parse_root

__all__ = ["load_urdf"]

_MOVABLE = ("revolute", "prismatic", "continuous")
_SKIPPED = ("fixed", "floating", "planar")
_FIX = "check that the file is a valid URDF (<robot name=...> with <link> and <joint> elements)"


def _read_root(path: Path) -> Element:
    """The ``<robot>`` element, parsed strictly (no recovery from malformed XML, no DTDs or entities)."""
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
    return root


def _as_float(value: str | None, path: Path, joint: str, where: str) -> float | None:
    """``float(value)``, ``None`` for a missing attribute; a BfcError naming ``<where>`` when not a number."""
    if value is None:
        return None
    try:
        out = float(value)
    except ValueError:
        raise BfcError(
            f"URDF joint '{joint}' has a non-numeric <{where}>: {value!r}", file=path, fix="write a number"
        ) from None
    if math.isnan(out):
        raise BfcError(f"URDF joint '{joint}' has <{where}> = NaN", file=path, fix="write a number")
    return out


def _require_link(elem: Element, tag: str, joint: str, path: Path) -> None:
    """A joint's ``<parent link=...>`` / ``<child link=...>`` must be there (the URDF spec requires both)."""
    child = elem.find(tag)
    if child is None or not child.get("link"):
        raise BfcError(f"URDF joint '{joint}' has no <{tag} link=...> element", file=path, fix=_FIX)


def _mimic(elem: Element, joint: str, path: Path) -> Mimic | None:
    """The joint's ``<mimic joint=... multiplier=... offset=...>``, if it has one."""
    mimic = elem.find("mimic")
    if mimic is None:
        return None
    parent = mimic.get("joint")
    if not parent:
        raise BfcError(f"URDF joint '{joint}' has a <mimic> without a 'joint' attribute", file=path, fix=_FIX)
    multiplier = _as_float(mimic.get("multiplier"), path, joint, "mimic multiplier")
    offset = _as_float(mimic.get("offset"), path, joint, "mimic offset")
    return Mimic(parent, 1.0 if multiplier is None else multiplier, 0.0 if offset is None else offset)


def _position_range(elem: Element, jtype: str, name: str, path: Path) -> tuple[float | None, float | None]:
    """``(lower, upper)`` of a revolute/prismatic joint (missing values are 0); ``(None, None)`` if continuous."""
    if jtype == "continuous":
        return None, None
    limit = elem.find("limit")
    if limit is None:
        raise BfcError(
            f"{jtype} joint '{name}' has no <limit> element",
            file=path,
            fix="add <limit lower=... upper=... effort=... velocity=...> or make it continuous",
        )
    lower = _as_float(limit.get("lower"), path, name, "limit lower") or 0.0
    upper = _as_float(limit.get("upper"), path, name, "limit upper") or 0.0
    if lower > upper:
        raise BfcError(
            f"joint '{name}' has lower limit {lower:g} above upper limit {upper:g}", file=path, fix="swap the limits"
        )
    return lower, upper


def _joint_type(elem: Element, name: str, path: Path) -> str:
    jtype = elem.get("type")
    if jtype not in _MOVABLE + _SKIPPED:
        raise BfcError(
            f"joint '{name}' has unknown type {jtype!r}",
            file=path,
            fix="use one of revolute, continuous, prismatic, fixed, floating, planar",
        )
    return jtype


def _movable_joint(elem: Element, jtype: str, name: str, index: int, path: Path) -> JointLimits:
    """One revolute, prismatic or continuous joint; ``index`` is its order among the movable joints."""
    lower, upper = _position_range(elem, jtype, name, path)
    limit = elem.find("limit")
    velocity = _as_float(limit.get("velocity"), path, name, "limit velocity") if limit is not None else None
    effort = _as_float(limit.get("effort"), path, name, "limit effort") if limit is not None else None
    return JointLimits(
        name=name,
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
        mimic=_mimic(elem, name, path),
    )


def _check_mimics(joints: list[JointLimits], every_name: set[str], path: Path) -> None:
    for joint in joints:
        if joint.mimic is not None and joint.mimic.joint not in every_name:
            raise BfcError(
                f"joint '{joint.name}' mimics joint '{joint.mimic.joint}', which this URDF does not have",
                file=path,
                fix="name an existing joint in <mimic joint=...>",
            )


def load_urdf(path: str | Path) -> RobotDescription:
    """Read the movable joints of a URDF file.

    ``revolute`` and ``prismatic`` joints are limited (a missing ``lower``/``upper`` is 0, as the URDF spec
    says); ``continuous`` joints are unlimited; ``fixed``, ``floating`` and ``planar`` joints are skipped (and
    listed in :attr:`RobotDescription.skipped`). Velocity and effort come from ``<limit velocity=...
    effort=...>``, a ``<mimic>`` element becomes :attr:`JointLimits.mimic`. The nominal pose is the zero pose.

    URDF has no ``qpos``/``qvel`` addresses: ``qpos_address`` and ``qvel_address`` are the joint's index
    among the movable joints, in file order.

    Args:
        path: The URDF file.

    Returns:
        The robot description, ``kind="urdf"``.

    Raises:
        BfcError: If the file is missing, not well-formed XML, not a URDF, or has invalid joints or limits.
    """
    source = str(path)
    path = Path(path)
    if not path.is_file():
        raise BfcError(
            "URDF file not found", file=source, fix="check the path (relative paths are relative to the spec)"
        )
    root = _read_root(path)
    joints: list[JointLimits] = []
    skipped: list[SkippedJoint] = []
    seen: set[str] = set()
    for elem in root.findall("joint"):
        name = elem.get("name")
        if not name:
            raise BfcError("a URDF <joint> element has no 'name' attribute", file=path, fix=_FIX)
        jtype = _joint_type(elem, name, path)
        if name in seen:
            raise BfcError(f"joint name '{name}' appears twice", file=path, fix="give every joint a unique name")
        seen.add(name)
        _require_link(elem, "parent", name, path)
        _require_link(elem, "child", name, path)
        if jtype in _SKIPPED:
            skipped.append(SkippedJoint(name, jtype))
        else:
            joints.append(_movable_joint(elem, jtype, name, len(joints), path))
    _check_mimics(joints, seen, path)
    return RobotDescription(
        source=source, kind="urdf", joints=tuple(joints), nominal_source="URDF zero pose", skipped=tuple(skipped)
    )
