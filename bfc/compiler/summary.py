"""Human-readable summary of a resolved spec (what ``bfc compile`` prints)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from rich.console import Group
from rich.table import Table
from rich.text import Text

from bfc.compiler.calibrate import ProbeBounds
from bfc.compiler.resolved import ResolvedBarrier, ResolvedEntry, ResolvedSpec
from bfc.robot.joints import nominal_position

__all__ = ["render_summary"]

_GUARDS = {
    "max_exponent": "state clipped so exponents stay <= {v:g} (exp = {e:.3g})",
    "max_excess": "state clipped at {v:g} range widths outside the bounds",
}


def _guard_text(barrier: ResolvedBarrier) -> str:
    import math

    parts = []
    for key, template in _GUARDS.items():
        if key in barrier.params:
            value = barrier.params[key]
            parts.append(template.format(v=value, e=math.exp(value) if key == "max_exponent" else 0.0))
    parts.append(f"rates clipped at +/-{barrier.max_rate:g}")
    return "; ".join(parts)


def _inside_text(entry: ResolvedEntry) -> Text:
    """``yes``, ``on bound`` or ``NO`` by :func:`~bfc.robot.joints.nominal_position` (as ``bfc inspect bounds``)."""
    if entry.nominal_inside is None or entry.nominal is None:
        return Text("-")
    if entry.nominal_inside:
        return Text("yes", style="green")
    on_bound = nominal_position(entry.lower, entry.upper, entry.nominal) == "on bound"
    return Text("on bound", style="bold red") if on_bound else Text("NO", style="bold red")


def _barrier_table(barrier: ResolvedBarrier) -> Table:
    delta = ", ".join(f"{k}={v:g}" for k, v in barrier.params.items() if k not in _GUARDS)
    title = (
        f"[bold]{barrier.name}[/]: {barrier.kernel}  delta=({delta})  gamma={barrier.gamma:g}  "
        f"weight={barrier.weight:g}  hdot={barrier.hdot}"
    )
    table = Table(title=title, title_justify="left", caption=f"guards: {_guard_text(barrier)}", caption_justify="left")
    for column in ("entry", "obs", "rate", "lower", "upper", "nominal", "inside", "bound from"):
        table.add_column(column, justify="right" if column in {"obs", "rate", "lower", "upper", "nominal"} else "left")
    for e in barrier.entries:
        p = e.provenance
        if p.source == "robot":
            origin = f"{p.file}: {p.joint} [{p.hard_lower:.4g}, {p.hard_upper:.4g}]"
            if p.lower_from and (p.lower_from, p.upper_from) != (p.file, p.file):
                origin = (
                    f"{p.joint} [{p.hard_lower:.4g} ({Path(p.lower_from).name}), "
                    f"{p.hard_upper:.4g} ({Path(p.upper_from).name})]"
                )
            if p.raw_unit == "deg":
                origin += f" (raw {p.raw_lower:g}..{p.raw_upper:g} deg)"
            if p.soft_factor != 1.0 or p.margin != 0.0:
                origin += f" x{p.soft_factor:g} about mid, margin {p.margin:g}"
        else:
            origin = "spec"
        inside = _inside_text(e)
        table.add_row(
            e.name,
            str(e.obs_index),
            "-" if e.velocity_index is None else str(e.velocity_index),
            f"{e.lower:.4f}",
            f"{e.upper:.4f}",
            "-" if e.nominal is None else f"{e.nominal:.4f}",
            inside,
            origin,
        )
    return table


def _robot_text(robot: str | list[str] | None) -> str:
    if robot is None:
        return "-"
    return robot if isinstance(robot, str) else " ∩ ".join(robot)


def _share(share: float) -> str:
    """A share as a percentage, ``<1%`` for a small one that is not zero."""
    return "<1%" if 0 < share < 0.005 else f"{share:.0%}"


def _probe_texts(name: str, probe: ProbeBounds) -> list[Text]:
    """The probe's share of steps outside a term's bounds, and the warning when a model's limits are soft."""
    entries = ", ".join(f"{entry} {_share(share)}" for entry, share in probe.by_entry.items() if share > 0)
    text = f"bounds under the probe [{name}]: outside on {_share(probe.outside)} of its {probe.steps} random-action"
    text += " steps"
    texts = [Text(text + (f" ({entries})" if entries else ""), style="cyan")]
    if probe.model_limits_soft:
        texts.append(
            Text(
                f"WARNING [{name}]: random actions are past the robot model's limits on "
                f"{_share(probe.model_limits_outside)} of the probe's steps, so the simulator does not hold them "
                "(MuJoCo's joint limits are soft and strong actuators push through): the barrier is then a cost "
                "that almost no policy can avoid. `bfc rollout SPEC` shows how far past; bounds.margin < 0 widens "
                "the bounds to the range the robot really reaches, or give explicit bounds",
                style="bold yellow",
            )
        )
    return texts


def render_summary(
    resolved: ResolvedSpec, lock_path: str | None = None, probe: Mapping[str, ProbeBounds] | None = None
) -> Group:
    """Render the resolved spec: env, dt, and per barrier its entries, bounds, parameters and checks.

    Args:
        resolved: The resolved spec.
        lock_path: Where its lock was written, if it was.
        probe: By term name, how often the ``weight: auto`` probe was outside the term's bounds
            (:func:`~bfc.compiler.calibrate.calibration_probe_bounds`); terms without one print no such line.
    """
    head = Text.assemble(
        ("env ", "bold"),
        f"{resolved.env.id}  obs_dim={resolved.obs_dim}  dt={resolved.dt:g}s ({resolved.dt_source})  "
        + (f"physics={resolved.env.backend}  " if resolved.env.backend else ""),
        ("robot ", "bold"),
        f"{_robot_text(resolved.robot)}  scale_by_dt={resolved.scale_by_dt}",
    )
    parts: list = [head]
    for barrier in resolved.barriers:
        parts.append(_barrier_table(barrier))
        c = barrier.calibration
        if c is not None:
            parts.append(
                Text(
                    f"weight: auto [{barrier.name}] = {c.weight:.6g}: probe of {c.steps} random-action steps (seed "
                    f"{c.seed}, {c.episodes} episode(s)): mean |r_task| = {c.task_mean_abs:.4g}, mean |r_BF| at "
                    f"weight 1 = {c.barrier_mean_abs:.4g}, target ratio {c.target:g}",
                    style="cyan",
                )
            )
        if probe is not None and barrier.name in probe:
            parts.extend(_probe_texts(barrier.name, probe[barrier.name]))
        for warning in barrier.warnings:
            parts.append(Text(f"WARNING [{barrier.name}]: {warning}", style="bold yellow"))
    footer = f"hash {resolved.content_hash()[:16]}"
    if lock_path:
        footer += f"  lock written to {lock_path}"
    parts.append(Text(footer, style="dim"))
    return Group(*parts)
