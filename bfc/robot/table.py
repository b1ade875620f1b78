"""Limits tables: joint limits typed from a datasheet or an SDK header, as a small YAML file.

    source: unitree_legged_sdk go1_const.h      # where the numbers come from (shown in provenance)
    joints:
      FR_hip_joint: [-1.047, 1.047]              # [lower, upper], radians (or metres for linear joints)

A table has no kinematics, addresses or nominal pose; it is meant to be intersected with a URDF or MJCF
of the same robot (a spec's ``robot:`` may list several sources), or compared with one
(``bfc inspect bounds robots/go1/go1.urdf --compare robots/go1/sdk_limits.yaml``).
"""

from __future__ import annotations

import math
from pathlib import Path

from bfc.errors import BfcError
from bfc.robot.joints import JointLimits, RobotDescription

__all__ = ["TABLE_SUFFIXES", "load_limits_table"]

TABLE_SUFFIXES = frozenset({".yaml", ".yml"})


def load_limits_table(path: str | Path) -> RobotDescription:
    """Read a limits table.

    Raises:
        BfcError: Missing file, bad YAML, or an entry that is not ``[lower, upper]`` with lower < upper.
    """
    import yaml

    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise BfcError(f"cannot read the limits table ({e.strerror})", file=path, fix="check the path") from e
    except yaml.YAMLError as e:
        raise BfcError(f"the limits table is not valid YAML ({e})", file=path, fix="correct the YAML") from e
    if not isinstance(raw, dict) or not isinstance(raw.get("joints"), dict) or not raw["joints"]:
        raise BfcError(
            "a limits table needs a 'joints' mapping of joint name to [lower, upper]",
            file=path,
            field="joints",
            fix="write joints: {FR_hip_joint: [-1.047, 1.047], ...}",
        )
    joints = []
    for name, pair in raw["joints"].items():
        ok = isinstance(pair, list) and len(pair) == 2 and all(isinstance(v, int | float) for v in pair)
        if not ok or not (math.isfinite(pair[0]) and math.isfinite(pair[1]) and pair[0] < pair[1]):
            raise BfcError(
                f"joint '{name}': {pair!r} is not [lower, upper] with lower < upper",
                file=path,
                field=f"joints.{name}",
                fix="give two finite numbers, lower first",
            )
        lower, upper = float(pair[0]), float(pair[1])
        joints.append(
            JointLimits(
                name=str(name),
                type="revolute",
                lower=lower,
                upper=upper,
                limited=True,
                velocity=None,
                effort=None,
                nominal=0.0,
                qpos_address=None,
                qvel_address=None,
                raw_lower=lower,
                raw_upper=upper,
                raw_unit="rad",
            )  # fmt: skip
        )
    source = str(raw.get("source", path.name))
    return RobotDescription(
        source=str(path), kind="table", joints=tuple(joints), nominal_source=f"none (limits table: {source})"
    )
