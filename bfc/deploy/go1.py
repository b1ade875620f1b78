"""``bfc deploy go1``: run a bundle on a Go1, simulated (``sim``), recorded (``replay``) or real (``unitree``).

:func:`deploy_go1` is what the CLI calls: it loads and validates the bundle (every manifest field, the manifest's
digest, every policy file's sha256, the kernels, the bounds against the robot's hard limits; see
:mod:`bfc.deploy.manifest`), builds the backend, runs the :class:`~bfc.deploy.loop.ControlLoop` and returns a
:class:`DeployReport` with the trip (if any), the loop timing, the log path and the log's metrics
(:func:`~bfc.deploy.log.summarise_log`). A refused bundle is a :class:`~bfc.errors.BfcError` (exit code 2 on the
command line) and nothing is sent; a run that ends in a trip (a signal included) exits 1.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from bfc.deploy.backends.base import Backend
from bfc.deploy.loop import ControlLoop, LoopResult
from bfc.deploy.manifest import MANIFEST_NAME, Manifest
from bfc.deploy.policy import load_policy
from bfc.deploy.safety import SafetyConfig
from bfc.errors import BfcError
from bfc.store.atomic import write_json_atomic

__all__ = [
    "BACKENDS", "COMMAND_NAMES", "LOG_SUFFIXES", "SUMMARY_NAME", "DeployReport", "check_command", "deploy_go1",
    "make_backend", "resolve_bundle", "write_summary",
]  # fmt: skip

BACKENDS = ("sim", "replay", "unitree")


@dataclass
class DeployReport(LoopResult):
    """What a deployment did: the loop's result plus the backend and the metrics of its log."""

    backend: str = ""
    """``sim``, ``replay`` or ``unitree``."""
    summary: dict[str, Any] = field(default_factory=dict)
    """Metrics of the log (:func:`bfc.deploy.log.summarise_log`)."""

    @property
    def trip_reason(self) -> str | None:
        """The trip's reason (``tilt``, ``joint_limit``, ...) or ``None``."""
        return self.trip.reason.value if self.trip is not None else None

    def lines(self) -> list[str]:
        """A short human-readable report."""
        out = [
            f"backend {self.backend}: {self.steps} periods ({self.ramp_steps} ramp, {self.policy_steps} policy, "
            f"{self.damping_steps} damping), ended by {self.end_reason}",
            f"trip: {self.trip}" if self.trip else "trip: none",
            f"timing: {self.timing.line()}",
        ]
        s = self.summary
        if s.get("policy_steps"):
            out.append(
                f"policy phase: energy {s.get('energy_J', float('nan')):.2f} J (|.| {s.get('energy_abs_J', 0):.2f} J), "
                f"mean power {s.get('mean_power_W', float('nan')):.1f} W, action change "
                f"{s.get('action_change', float('nan')):.4f}, violations {s.get('violation_fraction', 0):.3f}, "
                f"min h {s.get('min_h', float('nan')):.3f}"
            )
        if "final_base_height" in s and s.get("policy_steps"):
            out.append(
                f"sim ground truth: moved {s.get('distance_x_m', float('nan')):.2f} m in x at "
                f"{s.get('mean_vx', float('nan')):.2f} m/s, trunk height {s.get('min_base_height', float('nan')):.3f}"
                f" m lowest / {s.get('mean_base_height', float('nan')):.3f} m mean / {s['final_base_height']:.3f} m"
                " last in the policy phase"
            )
        if "tracking_error" in s:
            out.append(
                f"tracking: forward velocity {s['mean_forward_velocity']:.3f} m/s (body frame), mean |v - c| "
                f"{s['tracking_error']:.3f} m/s (vx alone {s['tracking_error_vx']:.3f}), "
                f"{s.get('energy_per_step', float('nan')):.3f} J per step"
            )
        if self.warnings:
            out.append(f"warnings: barrier h below threshold in {self.warnings} periods")
        if self.log_path:
            out.append(f"log: {self.log_path}")
        return out


def resolve_bundle(path: str | Path) -> Path:
    """The bundle directory: ``path`` itself, or ``path/deploy`` for a run directory.

    Raises:
        BfcError: Neither holds a ``manifest.json``.
    """
    path = Path(path)
    if path.is_file() and path.name == MANIFEST_NAME:
        return path.parent
    for candidate in (path, path / "deploy"):
        if (candidate / MANIFEST_NAME).is_file():
            return candidate
    raise BfcError("no deploy bundle here (no manifest.json)", file=path, fix="export the run first: `bfc export RUN`")


def make_backend(
    name: str, manifest: Manifest, *, realtime: bool, yes_real_robot: bool = False, **options: Any
) -> Backend:
    """Build a backend by name.

    Args:
        name: ``sim``, ``replay`` or ``unitree``.
        manifest: The bundle's manifest.
        realtime: Whether the loop runs in real time (the sim then runs its physics thread).
        yes_real_robot: The operator confirmed driving the real robot (required by ``unitree``).
        **options: Backend options (sim: ``noise``, ``latency_periods``, ``init_pose``, ``physics_dt``, ``seed``,
            ``damping_kd``; replay: ``states`` (a list or a log path); unitree: ``local_port``, ``target_ip``,
            ``target_port``, ``damping_kd``, ...).

    Raises:
        BfcError: Unknown backend, missing options, or ``unitree`` without confirmation.
    """
    if name == "sim":
        from bfc.deploy.backends.sim import SimBackend

        return SimBackend(manifest, realtime=realtime, **options)
    if name == "replay":
        from bfc.deploy.backends.replay import ReplayBackend

        if "states" not in options:
            raise BfcError("the replay backend needs states", fix="pass states=<log.npz> or a list of RobotState")
        return ReplayBackend(**options)
    if name == "unitree":
        from bfc.deploy.backends.unitree import UnitreeBackend

        return UnitreeBackend(manifest, confirmed=yes_real_robot, **options)
    raise BfcError(f"unknown deploy backend {name!r}", fix=f"choose one of {list(BACKENDS)}")


LOG_SUFFIXES = (".npz", ".jsonl")
"""Log file types; any other ``--log`` names a directory."""
SUMMARY_NAME = "summary.json"
"""The deployment summary written into a ``--log`` directory."""
COMMAND_NAMES = ("vx", "vy", "yaw_rate")
"""The command entries, in order."""
RANGE_TOL = 1e-9
"""Slack of the range check (a command typed as the range's end is inside)."""


def deploy_go1(
    bundle: str | Path,
    backend: str = "sim",
    duration_s: float = 10.0,
    command: Sequence[float] = (0.5, 0.0, 0.0),
    yes_real_robot: bool = False,
    log_path: str | Path | None = None,
    realtime: bool | None = None,
    *,
    runtime: str = "onnx",
    allow_outside_training_range: bool = False,
    safety: SafetyConfig | None = None,
    ramp_s: float = 2.0,
    damp_s: float = 0.5,
    echo: Callable[[str], None] | None = None,
    **backend_options: Any,
) -> DeployReport:
    """Run a deploy bundle on a Go1 backend.

    Args:
        bundle: The bundle directory (or a run directory holding ``deploy/``).
        backend: ``sim``, ``replay`` or ``unitree``.
        duration_s: Run length, the 2 s start-up ramp included (s).
        command: ``(vx, vy, yaw_rate)`` for the whole run.
        yes_real_robot: Confirmation required by the ``unitree`` backend (the CLI's ``--yes-real-robot``).
        log_path: Per-step log (``.npz`` or ``.jsonl``), or a directory (any other name): then ``DIR/log.npz`` and
            ``DIR/summary.json`` (:func:`write_summary`). Default ``<bundle>/logs/deploy-<backend>.npz``.
        realtime: Pace the loop with the clock. Default: ``True`` for ``unitree``, ``False`` (as fast as possible,
            physics in lock-step) for ``sim`` and ``replay``.
        runtime: Policy runtime, ``onnx`` or ``torchscript``.
        allow_outside_training_range: Run a command outside the range the policy was trained on (the bundle's
            ``command_ranges``); refused otherwise.
        safety: Safety limits (default :class:`SafetyConfig`).
        ramp_s: Start-up ramp to the default pose (s).
        damp_s: Damping time at the end before stopping (s).
        echo: Called with trip / warning lines (default: print to stderr).
        **backend_options: Passed to the backend (see :func:`make_backend`).

    Returns:
        The report.

    Raises:
        ManifestMismatch: The bundle does not fit the backend's robot (nothing was sent).
        BfcError: Bad, edited or unsafe bundle (nothing was sent), backend or options; ``unitree`` without
            ``yes_real_robot``.
    """
    directory = resolve_bundle(bundle)
    manifest = Manifest.load(directory)
    manifest.verify_files(directory)  # the whole bundle, not only the runtime's file: an edit to either is refused
    echo = echo or (lambda line: print(line, file=sys.stderr))
    check_command(manifest, command, allow_outside_training_range, echo)
    if realtime is None:
        realtime = backend == "unitree"
    policy = load_policy(directory, runtime=runtime, manifest=manifest)
    robot = make_backend(backend, manifest, realtime=realtime, yes_real_robot=yes_real_robot, **backend_options)
    summary_path = None
    if log_path is None:
        log_path = directory / "logs" / f"deploy-{backend}.npz"
    elif Path(log_path).suffix not in LOG_SUFFIXES:
        summary_path = Path(log_path) / SUMMARY_NAME
        log_path = Path(log_path) / "log.npz"
    loop = ControlLoop(
        manifest,
        policy,
        robot,
        command=command,
        duration_s=duration_s,
        ramp_s=ramp_s,
        damp_s=damp_s,
        safety=safety,
        realtime=realtime,
        log_path=log_path,
        echo=echo,
    )
    result = loop.run()
    from bfc.deploy.log import summarise_log

    summary = summarise_log(result.log_path) if result.log_path is not None else {}
    loop_fields = {f.name: getattr(result, f.name) for f in fields(LoopResult)}
    report = DeployReport(**loop_fields, backend=backend, summary=summary)
    if summary_path is not None:
        write_summary(summary_path, report, directory, command)
    return report


def check_command(
    manifest: Manifest, command: Sequence[float], allow_outside: bool, echo: Callable[[str], None]
) -> None:
    """Refuse a command outside the bundle's training ranges (unless ``allow_outside``).

    Raises:
        BfcError: A command entry outside its ``(low, high)``, naming the entry, its range and the flag.
    """
    ranges = manifest.command_ranges
    if ranges is None:
        echo("warning: the bundle (format 2) records no training command range; the command is not checked")
        return
    outside = [
        f"{name} = {value:g} (trained on {low:g} .. {high:g})"
        for name, value, (low, high) in zip(COMMAND_NAMES, command, ranges, strict=True)
        if not low - RANGE_TOL <= value <= high + RANGE_TOL
    ]
    if outside and not allow_outside:
        raise BfcError(
            f"--command is outside the range the policy was trained on: {'; '.join(outside)}",
            field="--command",
            fix="give a command inside the training range, or pass --allow-outside-training-range to run it anyway",
        )
    if outside:
        echo(f"warning: command outside the training range: {'; '.join(outside)}")


def write_summary(path: Path, report: DeployReport, bundle: Path, command: Sequence[float]) -> None:
    """``summary.json`` of a deployment: the tracking and energy figures first, then every log metric.

    Keys: ``mean_forward_velocity``, ``tracking_error`` (mean ``|v - c|`` of the planar velocity after the ramp),
    ``tracking_error_vx``, ``energy_per_step`` (J per policy step, ``|tau qd| dt``), ``trip`` (``None`` or its
    reason), ``duration_s``; then ``command``, ``backend``, ``bundle``, ``end_reason`` and ``log``: all of
    :func:`bfc.deploy.log.summarise_log`.
    """
    s = report.summary
    body = {
        "mean_forward_velocity": s.get("mean_forward_velocity"),
        "tracking_error": s.get("tracking_error"),
        "tracking_error_vx": s.get("tracking_error_vx"),
        "energy_per_step": s.get("energy_per_step"),
        "trip": report.trip_reason,
        "trip_message": str(report.trip) if report.trip is not None else None,
        "duration_s": s.get("duration_s"),
        "command": [float(v) for v in command],
        "backend": report.backend,
        "bundle": str(bundle),
        "end_reason": report.end_reason,
        "log": s,
    }
    write_json_atomic(path, body)
