"""Human-readable summary of a resolved spec (what ``bfc compile`` prints)."""

from __future__ import annotations

from pathlib import Path

from rich.console import Group
from rich.table import Table
from rich.text import Text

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


def render_summary(resolved: ResolvedSpec, lock_path: str | None = None) -> Group:
    """Render the resolved spec: env, dt, and per barrier its entries, bounds, parameters and checks."""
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
        for warning in barrier.warnings:
            parts.append(Text(f"WARNING [{barrier.name}]: {warning}", style="bold yellow"))
    footer = f"hash {resolved.content_hash()[:16]}"
    if lock_path:
        footer += f"  lock written to {lock_path}"
    parts.append(Text(footer, style="dim"))
    return Group(*parts)
