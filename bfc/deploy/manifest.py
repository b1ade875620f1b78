"""The deploy bundle's manifest: everything the control loop needs besides the policy weights.

A bundle (``<run>/deploy/`` by default) holds ``policy.pt`` (TorchScript), ``policy.onnx`` and ``manifest.json``.
The manifest says how to build the policy's observation from robot state, how to turn its action into joint
targets, which gains to send, in which motor order, and which barrier bounds the runtime safety enforces. It is
written by :func:`bfc.deploy.export.export_run` from the run's env and lock file (never retyped) and read by the
loop, which refuses to start when it does not match the robot (:meth:`Manifest.check_against`).

Observation entry ``i`` is ``scale_i * (raw_i - offset_i)``, where ``raw`` comes from the group's source
(:data:`OBS_SOURCES`). Joint target ``j`` is ``default_j + scale_j * clip(a_j, -clip, clip)``.

Joint order: ``joints`` is the policy's order; ``motor_order`` is the Unitree SDK's motor order by joint name
(FR(0, 1, 2), FL(3, 4, 5), RR(6, 7, 8), RL(9, 10, 11), each hip, thigh, calf) and ``motor_index[j]`` the SDK
motor of policy joint ``j`` (``motor_order[motor_index[j]] == joints[j]``, checked at load). The backends remap
with ``motor_index`` only; the names are there to check it.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from bfc.errors import BfcError

if TYPE_CHECKING:
    from bfc.barrier.compiled import Barrier
    from bfc.deploy.backends.base import RobotDescription

__all__ = [
    "MANIFEST_NAME",
    "OBS_SOURCES",
    "SDK_MOTOR_ORDER",
    "ActionLayout",
    "BarrierEntry",
    "BarrierManifest",
    "BarrierTermManifest",
    "ControlSpec",
    "Manifest",
    "ManifestMismatch",
    "ObsGroup",
    "ObsLayout",
    "PDGains",
    "PolicyFile",
    "RunSource",
    "sha256_file",
]

MANIFEST_NAME = "manifest.json"
FORMAT_VERSION = 1

SDK_MOTOR_ORDER = tuple(f"{leg}_{part}_joint" for leg in ("FR", "FL", "RR", "RL") for part in ("hip", "thigh", "calf"))
"""The Unitree legged SDK's motor order (``FR_0 .. RL_2``) as joint names."""

ObsSource = Literal["base_ang_vel", "projected_gravity", "command", "joint_pos", "joint_vel", "last_action"]
OBS_SOURCES: dict[str, str] = {
    "base_ang_vel": "IMU gyroscope, body frame (rad/s), 3 entries",
    "projected_gravity": "R(quat)^T (0, 0, -1) from the IMU quaternion (w, x, y, z), 3 entries",
    "command": "the operator's command (vx, vy, yaw rate for the velocity task), 3 entries",
    "joint_pos": "joint positions (rad), policy joint order",
    "joint_vel": "joint velocities (rad/s), policy joint order",
    "last_action": "the previous clipped policy action (0 before the first policy step)",
}
"""What each observation group reads."""


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class ObsGroup(_Model):
    """A contiguous block of the observation read from one source."""

    source: ObsSource
    start: int = Field(ge=0)
    size: int = Field(gt=0)


class ObsLayout(_Model):
    """Names, scales and offsets of each observation entry, and the groups they come from."""

    names: tuple[str, ...]
    scales: tuple[float, ...]
    offsets: tuple[float, ...]
    groups: tuple[ObsGroup, ...]

    @model_validator(mode="after")
    def _check(self) -> ObsLayout:
        n = len(self.names)
        if len(self.scales) != n or len(self.offsets) != n:
            raise ValueError(f"obs names ({n}), scales ({len(self.scales)}) and offsets ({len(self.offsets)}) differ")
        at = 0
        for g in self.groups:
            if g.start != at:
                raise ValueError(f"obs group {g.source!r} starts at {g.start}, expected {at} (groups must tile)")
            at += g.size
        if at != n:
            raise ValueError(f"obs groups cover {at} entries, the layout has {n}")
        return self

    @property
    def size(self) -> int:
        """Observation length."""
        return len(self.names)


class ActionLayout(_Model):
    """How an action becomes joint targets: ``default + scale * clip(a, -clip, clip)``."""

    scale: tuple[float, ...]
    """Radians of target per action unit, policy joint order."""
    default_pose: tuple[float, ...]
    """Target at zero action (rad), policy joint order."""
    clip: float = Field(gt=0)
    """Actions are clipped to ``[-clip, clip]`` (the training env's ``clip_actions``)."""


class PDGains(_Model):
    """Joint PD gains and torque limits, policy joint order."""

    kp: tuple[float, ...]
    kd: tuple[float, ...]
    torque_limit: tuple[float, ...]


class ControlSpec(_Model):
    """Control rate of the policy and of the training physics."""

    rate_hz: float = Field(gt=0)
    dt: float = Field(gt=0)
    train_physics_dt: float = Field(gt=0)
    decimation: int = Field(gt=0)


class BarrierEntry(_Model):
    """One constrained observation entry of a barrier term (bounds in physical units)."""

    name: str
    obs_index: int
    velocity_index: int | None = None
    lower: float
    upper: float
    obs_offset: float = 0.0
    obs_scale: float = 1.0
    velocity_scale: float = 1.0


class BarrierTermManifest(_Model):
    """One compiled barrier term: kernel, its parameters (``a``, ``b`` = the spec's delta), gamma, entries."""

    name: str
    kernel: str
    params: dict[str, float]
    gamma: float
    weight: float
    hdot: str
    max_rate: float
    entries: tuple[BarrierEntry, ...]


class BarrierManifest(_Model):
    """The compiled barrier of the run, term by term, enough to rebuild the same :class:`Barrier`."""

    dt: float
    scale_by_dt: bool
    terms: tuple[BarrierTermManifest, ...]

    @classmethod
    def from_barrier(cls, barrier: Barrier) -> BarrierManifest:
        """Record a compiled barrier."""
        terms = []
        for t in barrier.terms:
            d = len(t.obs_indices)
            offsets = t.obs_offset or (0.0,) * d
            scales = t.obs_scale or (1.0,) * d
            vscales = t.velocity_scale or (1.0,) * d
            entries = tuple(
                BarrierEntry(
                    name=t.entry_names[i],
                    obs_index=t.obs_indices[i],
                    velocity_index=t.velocity_indices[i] if t.velocity_indices is not None else None,
                    lower=t.lower[i],
                    upper=t.upper[i],
                    obs_offset=offsets[i],
                    obs_scale=scales[i],
                    velocity_scale=vscales[i],
                )
                for i in range(d)
            )
            terms.append(
                BarrierTermManifest(
                    name=t.name,
                    kernel=t.kernel_name,
                    params={k: float(v) for k, v in t.params.items()},
                    gamma=t.gamma,
                    weight=t.weight,
                    hdot=t.hdot,
                    max_rate=t.max_rate,
                    entries=entries,
                )
            )
        return cls(dt=barrier.dt, scale_by_dt=barrier.scale_by_dt, terms=tuple(terms))

    def compile(self, check_nan: bool = False) -> Barrier:
        """Rebuild the compiled barrier (the same constants the run was shaped with).

        Args:
            check_nan: Raise on NaN constrained entries (off: the safety monitor checks finiteness itself).
        """
        from bfc.barrier.compiled import Barrier
        from bfc.compiler.compile import compile_terms

        terms = compile_terms(self.terms)
        return Barrier(terms=terms, dt=self.dt, scale_by_dt=self.scale_by_dt, check_nan=check_nan)

    def joint_bounds(self, joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Per-joint bounds: the intersection over every term that constrains the joint (by entry name).

        Returns:
            ``(lower, upper)``, each ``[len(joints)]``; ``-inf`` / ``+inf`` for joints no term constrains.
        """
        lower = np.full(len(joints), -np.inf)
        upper = np.full(len(joints), np.inf)
        where = {name: j for j, name in enumerate(joints)}
        for t in self.terms:
            for e in t.entries:
                j = where.get(e.name)
                if j is not None:
                    lower[j] = max(lower[j], e.lower)
                    upper[j] = min(upper[j], e.upper)
        return lower, upper


class PolicyFile(_Model):
    """One exported policy file of the bundle."""

    file: str
    sha256: str
    input_name: str = "obs"
    output_name: str = "actions"
    opset: int | None = None


class RunSource(_Model):
    """Where the bundle came from."""

    run_dir: str
    run_id: str
    checkpoint: str
    timesteps: int
    algo: str
    shaping: bool
    seed: int


class Manifest(_Model):
    """The deploy manifest (``manifest.json``)."""

    format_version: int = FORMAT_VERSION
    bfc_version: str
    created_at: str
    spec_hash: str
    env_id: str
    task: str
    robot: Literal["go1"]
    source: RunSource
    control: ControlSpec
    joints: tuple[str, ...]
    """Policy joint order."""
    motor_order: tuple[str, ...] = SDK_MOTOR_ORDER
    """The SDK's motor order by joint name."""
    motor_index: tuple[int, ...]
    """SDK motor index of each policy joint (explicit even when it is the identity)."""
    obs: ObsLayout
    action: ActionLayout
    gains: PDGains
    barrier: BarrierManifest
    normalizer_folded: bool
    """The observation normalizer is folded into the policy's first layer (the files take raw observations)."""
    policy: dict[str, PolicyFile]
    """Exported files by format (``torchscript``, ``onnx``)."""

    @model_validator(mode="after")
    def _check(self) -> Manifest:
        n = len(self.joints)
        for name, values in (
            ("motor_index", self.motor_index),
            ("action.scale", self.action.scale),
            ("action.default_pose", self.action.default_pose),
            ("gains.kp", self.gains.kp),
            ("gains.kd", self.gains.kd),
            ("gains.torque_limit", self.gains.torque_limit),
        ):
            if len(values) != n:
                raise ValueError(f"{name} has {len(values)} entries, joints has {n}")
        if sorted(self.motor_index) != list(range(len(self.motor_order))) or len(self.motor_order) != n:
            raise ValueError(f"motor_index {self.motor_index} is not a permutation of the {n} SDK motors")
        for j, m in enumerate(self.motor_index):
            if self.motor_order[m] != self.joints[j]:
                raise ValueError(
                    f"motor_index maps joint {self.joints[j]!r} to SDK motor {m} ({self.motor_order[m]!r})"
                )
        for g in self.obs.groups:
            if g.source in {"joint_pos", "joint_vel", "last_action"} and g.size != n:
                raise ValueError(f"obs group {g.source!r} has {g.size} entries, the robot has {n} joints")
        return self

    # -- files ------------------------------------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | Path) -> Manifest:
        """Read ``manifest.json`` (or the one in a bundle directory).

        Raises:
            BfcError: Missing, unreadable or invalid manifest.
        """
        path = Path(path)
        if path.is_dir():
            path = path / MANIFEST_NAME
        try:
            return cls.model_validate_json(path.read_text(encoding="utf-8"))
        except OSError as e:
            raise BfcError(
                f"cannot read the deploy manifest ({e.strerror})", file=path, fix="export the run with `bfc export RUN`"
            ) from e
        except ValidationError as e:
            raise BfcError(
                f"invalid deploy manifest: {e.errors()[0]['msg']} at {'.'.join(map(str, e.errors()[0]['loc']))}",
                file=path,
                fix="re-export the run with `bfc export RUN` instead of editing the manifest",
            ) from e

    def to_json(self) -> str:
        """The manifest as indented JSON."""
        return json.dumps(self.model_dump(mode="json"), indent=2) + "\n"

    def verify_file(self, bundle: str | Path, fmt: str) -> Path:
        """Check one policy file's sha256 and return its path.

        Raises:
            BfcError: The file is missing or its content changed since export.
        """
        entry = self.policy[fmt]
        path = Path(bundle) / entry.file
        if not path.is_file():
            raise BfcError(f"the bundle's {fmt} policy is missing", file=path, fix="re-export the run")
        digest = sha256_file(path)
        if digest != entry.sha256:
            raise BfcError(
                f"the {fmt} policy's sha256 is {digest[:12]}..., the manifest says {entry.sha256[:12]}...",
                file=path,
                fix="the file changed after export; re-export the run with `bfc export RUN`",
            )
        return path

    def verify_files(self, bundle: str | Path) -> None:
        """Check every policy file's sha256.

        Raises:
            BfcError: A file is missing or its content changed since export.
        """
        for fmt in self.policy:
            self.verify_file(bundle, fmt)

    # -- derived arrays ---------------------------------------------------------------------------------------
    def array(self, name: str) -> np.ndarray:
        """A manifest vector as a float64 array (``[12]`` or ``[obs]``).

        Args:
            name: ``kp``, ``kd``, ``torque_limit``, ``action_scale``, ``default_pose``, ``obs_scale`` or ``obs_offset``.
        """
        values = {
            "kp": self.gains.kp,
            "kd": self.gains.kd,
            "torque_limit": self.gains.torque_limit,
            "action_scale": self.action.scale,
            "default_pose": self.action.default_pose,
            "obs_scale": self.obs.scales,
            "obs_offset": self.obs.offsets,
        }[name]
        return np.asarray(values, dtype=np.float64)

    def group(self, source: str) -> ObsGroup | None:
        """The observation group reading ``source``, if any."""
        return next((g for g in self.obs.groups if g.source == source), None)

    # -- checks -----------------------------------------------------------------------------------------------
    def check_against(self, robot: RobotDescription) -> list[str]:
        """Every way this bundle does not fit ``robot`` (empty: it fits).

        Checks the robot's name, its joint count and names, its motor order against the bundle's
        ``motor_order`` (the order ``motor_index`` remaps to), and the observation size it expects.
        """
        problems = []
        if robot.name != self.robot:
            problems.append(f"robot: bundle is for {self.robot!r}, the backend drives {robot.name!r}")
        ours, theirs = tuple(self.motor_order), tuple(robot.joint_names)
        if len(theirs) != len(self.joints):
            problems.append(f"joint count: bundle has {len(self.joints)} joints, robot has {len(theirs)}")
        missing = [n for n in self.joints if n not in theirs]
        extra = [n for n in theirs if n not in self.joints]
        if missing or extra:
            problems.append(f"joint names: robot lacks {missing}, bundle lacks {extra}")
        elif ours != theirs:
            problems.append(
                "motor order: the bundle remaps to " + ", ".join(f"{i}={n}" for i, n in enumerate(ours))
                + "; the robot's motors are " + ", ".join(f"{i}={n}" for i, n in enumerate(theirs))
            )  # fmt: skip
        if robot.obs_dim is not None and robot.obs_dim != self.obs.size:
            problems.append(f"observation size: bundle policy reads {self.obs.size}, robot side builds {robot.obs_dim}")
        return problems

    def require_match(self, robot: RobotDescription) -> None:
        """Raise :class:`ManifestMismatch` unless :meth:`check_against` finds nothing."""
        problems = self.check_against(robot)
        if problems:
            raise ManifestMismatch(problems, self, robot)


class ManifestMismatch(BfcError):
    """The bundle does not match the robot the loop was started on; nothing was sent.

    Args:
        problems: What differs, one line each.
        manifest: The bundle's manifest.
        robot: The backend's robot.
    """

    def __init__(self, problems: list[str], manifest: Manifest, robot: RobotDescription) -> None:
        self.problems = list(problems)
        bundle_side = (
            f"bundle: robot {manifest.robot!r}, {len(manifest.joints)} joints in motor order "
            f"{list(manifest.motor_order)}, obs size {manifest.obs.size}"
        )
        robot_side = (
            f"robot: {robot.name!r}, {len(robot.joint_names)} joints in motor order {list(robot.joint_names)}, "
            f"obs size {robot.obs_dim if robot.obs_dim is not None else 'any'}"
        )
        super().__init__(
            "the deploy bundle does not match the robot, nothing was sent: "
            + "; ".join(self.problems) + f" [{bundle_side}] [{robot_side}]",
            fix="export the bundle from a run of this robot's env, or fix the backend's joint order",
        )  # fmt: skip


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()
