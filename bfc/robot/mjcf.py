"""Joint limits from an MJCF file or a compiled MuJoCo model."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from bfc.errors import BfcError
from bfc.robot.joints import JointLimits, Mimic, RobotDescription, SkippedJoint
from bfc.robot.xml import ParseError, parse_root

if TYPE_CHECKING:
    import mujoco
    import numpy as np

__all__ = ["compiler_angle_is_degree", "describe_model", "load_mjcf"]

_HINGE, _SLIDE = 3, 2  # mujoco.mjtJoint.mjJNT_HINGE / mjJNT_SLIDE (free = 0 and ball = 1 are skipped)
_SKIPPED_TYPES = {0: "free", 1: "ball"}
_EQ_JOINT = 2  # mujoco.mjtEq.mjEQ_JOINT


def compiler_angle_is_degree(path: str | Path) -> bool:
    """Whether an MJCF file writes angles in degrees (``<compiler angle=...>``, MuJoCo's default is degree).

    Follows ``<include file=...>`` (relative to the main file's folder, then the including file's folder);
    the last ``angle`` attribute seen in document order wins. Unreadable includes are ignored: this only
    decides how raw values are reported, the compiled model is authoritative.

    Args:
        path: The main MJCF file.

    Returns:
        ``True`` for ``angle="degree"`` (or no ``angle`` attribute), ``False`` for ``angle="radian"``.
    """
    main_dir = Path(path).parent
    angle = "degree"
    seen: set[Path] = set()

    def walk(file: Path) -> None:
        nonlocal angle
        file = file.resolve()
        if file in seen:
            return
        seen.add(file)
        try:
            root = parse_root(file)
        except (OSError, ParseError, BfcError):
            return
        for elem in root.iter():
            if elem.tag == "compiler" and "angle" in elem.attrib:
                angle = elem.attrib["angle"].strip().lower()
            elif elem.tag == "include" and "file" in elem.attrib:
                name = Path(elem.attrib["file"])
                candidates = [name] if name.is_absolute() else [main_dir / name, file.parent / name]
                for candidate in candidates:
                    if candidate.is_file():
                        walk(candidate)
                        break

    walk(Path(path))
    return angle != "radian"


def _joint_effort(model: mujoco.MjModel, joint_id: int) -> float | None:
    """Effort limit of a joint: its actuatorfrcrange, else the first actuator driving it."""
    import mujoco

    if bool(model.jnt_actfrclimited[joint_id]):
        return float(max(abs(model.jnt_actfrcrange[joint_id, 0]), abs(model.jnt_actfrcrange[joint_id, 1])))
    joint_trn = (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT))
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) not in joint_trn or int(model.actuator_trnid[a, 0]) != joint_id:
            continue
        gear = abs(float(model.actuator_gear[a, 0]))
        if bool(model.actuator_forcelimited[a]):
            lo, hi = model.actuator_forcerange[a]
            return float(max(abs(lo), abs(hi))) * gear
        is_motor = int(model.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED) and int(
            model.actuator_biastype[a]
        ) == int(mujoco.mjtBias.mjBIAS_NONE)
        if is_motor and bool(model.actuator_ctrllimited[a]):
            lo, hi = model.actuator_ctrlrange[a]
            return float(max(abs(lo), abs(hi))) * abs(float(model.actuator_gainprm[a, 0])) * gear
    return None


def _joint_mimics(model: mujoco.MjModel, names: list[str]) -> dict[int, Mimic]:
    """Joint id -> the joint it follows, from active ``<equality><joint joint1 joint2 polycoef>`` constraints.

    MuJoCo's constraint is ``q1 - q1_0 = c0 + c1 (q2 - q2_0) + c2 (q2 - q2_0)^2 + ...``; the linear part is
    URDF's mimic (``c1`` the multiplier, ``c0`` the offset, exact when both ``qpos0`` are zero, as usual). A
    constraint without ``joint2`` (joint1 held at a constant) follows no joint and is not a mimic.
    """
    out: dict[int, Mimic] = {}
    for e in range(model.neq):
        if int(model.eq_type[e]) != _EQ_JOINT or not bool(model.eq_active0[e]) or int(model.eq_obj2id[e]) < 0:
            continue
        offset, multiplier = float(model.eq_data[e, 0]), float(model.eq_data[e, 1])
        out[int(model.eq_obj1id[e])] = Mimic(names[int(model.eq_obj2id[e])], multiplier, offset)
    return out


def _raw(value: float, degree: bool) -> float:
    return round(math.degrees(value), 9) if degree else value


def describe_model(
    model: mujoco.MjModel,
    *,
    source: str,
    kind: str,
    nominal_qpos: np.ndarray | Sequence[float],
    nominal_source: str,
    degree: bool | None,
) -> RobotDescription:
    """Describe the hinge and slide joints of a compiled MuJoCo model.

    Args:
        model: The compiled model; limits are read from ``jnt_range`` where ``jnt_limited``.
        source: Recorded as :attr:`RobotDescription.source`.
        kind: ``"mjcf"`` or ``"gym"``.
        nominal_qpos: Full ``qpos`` vector of the nominal pose.
        nominal_source: Recorded as :attr:`RobotDescription.nominal_source`.
        degree: Whether the file wrote hinge ranges in degrees; ``None`` when unknown (raw values in radians).

    Returns:
        The description; free and ball joints are skipped (listed in ``skipped``).
    """
    joints: list[JointLimits] = []
    skipped: list[SkippedJoint] = []
    names = [model.joint(j).name or f"joint{j}" for j in range(model.njnt)]
    mimics = _joint_mimics(model, names)
    for j in range(model.njnt):
        jtype = int(model.jnt_type[j])
        if jtype not in (_HINGE, _SLIDE):
            skipped.append(SkippedJoint(names[j], _SKIPPED_TYPES.get(jtype, str(jtype))))
            continue
        hinge = jtype == _HINGE
        limited = bool(model.jnt_limited[j])
        lower = upper = raw_lower = raw_upper = None
        if limited:
            lower, upper = float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1])
            in_degrees = hinge and bool(degree)
            raw_lower, raw_upper = _raw(lower, in_degrees), _raw(upper, in_degrees)
        qpos_address = int(model.jnt_qposadr[j])
        joints.append(
            JointLimits(
                name=names[j],
                type="hinge" if hinge else "slide",
                lower=lower,
                upper=upper,
                limited=limited,
                velocity=None,
                effort=_joint_effort(model, j),
                nominal=float(nominal_qpos[qpos_address]),
                qpos_address=qpos_address,
                qvel_address=int(model.jnt_dofadr[j]),
                raw_lower=raw_lower,
                raw_upper=raw_upper,
                raw_unit=("deg" if degree else "rad") if hinge else "m",
                mimic=mimics.get(j),
            )
        )
    return RobotDescription(
        source=source, kind=kind, joints=tuple(joints), nominal_source=nominal_source, skipped=tuple(skipped)
    )


def load_mjcf(path: str | Path, keyframe: str | None = None) -> RobotDescription:
    """Read the hinge and slide joints of an MJCF file.

    MuJoCo compiles the file, so ``limited="auto"`` (with ``autolimits``, on by default) and
    ``<compiler angle="degree">`` (MuJoCo's default) are already resolved: ``lower``/``upper`` are radians or
    metres. ``raw_lower``/``raw_upper`` report hinge ranges in the file's unit (degrees unless the file says
    ``angle="radian"``). Effort comes from ``actuatorfrcrange`` or the actuator driving the joint; MJCF has
    no velocity limits.

    Args:
        path: The MJCF file (``.xml`` or ``.mjcf``).
        keyframe: Name of a ``<key>`` whose ``qpos`` is the nominal pose; ``None`` uses ``qpos0``.

    Returns:
        The robot description, ``kind="mjcf"``.

    Raises:
        BfcError: If the file is missing, MuJoCo cannot compile it, or the keyframe does not exist.
    """
    import mujoco

    source = str(path)
    path = Path(path)
    if not path.is_file():
        raise BfcError(
            "MJCF file not found", file=source, fix="check the path (relative paths are relative to the spec)"
        )
    with contextlib.suppress(ParseError, OSError):  # MuJoCo reports malformed files with the line, below
        parse_root(path)  # refuses DTDs and entities before MuJoCo's parser sees the file
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:  # MuJoCo raises ValueError with a multi-line message
        message = " ".join(str(exc).split())
        raise BfcError(
            f"MuJoCo cannot load the model: {message}",
            file=source,
            fix="fix the MJCF at the place MuJoCo names (check it with `python -m mujoco.viewer`)",
        ) from None
    if keyframe is None:
        nominal_qpos, nominal_source = model.qpos0, "qpos0"
    else:
        keys = [model.key(k).name for k in range(model.nkey)]
        if keyframe not in keys:
            listing = ", ".join(f"'{k}'" for k in keys if k) or "(none)"
            raise BfcError(
                f"model has no keyframe '{keyframe}'; its keyframes are: {listing}",
                file=source,
                fix="use one of the listed keyframes, or leave the keyframe out to use qpos0",
            )
        nominal_qpos, nominal_source = model.key_qpos[keys.index(keyframe)], f"keyframe '{keyframe}'"
    return describe_model(
        model,
        source=source,
        kind="mjcf",
        nominal_qpos=nominal_qpos,
        nominal_source=nominal_source,
        degree=compiler_angle_is_degree(path),
    )
