"""The PNG plots of a comparison report (matplotlib, without pyplot's global state)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from bfc.experiment.labels import second_plot_name
from bfc.experiment.statistics import as_float
from bfc.store.atomic import durable_save

__all__ = ["plot_curve", "plot_energy_velocity", "plot_stabilise", "plot_terms", "plot_violations", "write_plots"]


def _save(fig: Any, path: Path) -> None:
    """Save a matplotlib figure as PNG, durably and atomically."""
    durable_save(path, lambda tmp: fig.savefig(tmp, dpi=120, format="png"), unique_tmp=True)


def _figure(ncols: int = 1) -> tuple[Any, list[Any]]:
    """A pyplot-free figure (Agg canvas, no global state) with ``ncols`` axes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5 * ncols, 4.2), layout="constrained")
    return fig, list(np.atleast_1d(fig.subplots(1, ncols)))


def _no_data(ax: Any, text: str = "no finished runs yet") -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="grey")


def _legend_or_note(ax: Any, drawn: bool, note: str = "no finished runs yet") -> None:
    """A legend when something was drawn, else the note that says why the axes are empty."""
    if drawn:
        ax.legend(loc="best", fontsize="small")
    else:
        _no_data(ax, note)


def _mean_band(ax: Any, x: np.ndarray, c: dict[str, Any], colour: int, **line: Any) -> None:
    """A variant's mean curve and its 95% CI band (``c``: ``mean``, ``ci_low``, ``ci_high``, each ``[len(x)]``)."""
    ax.plot(x, np.asarray(c["mean"], dtype=np.float64), color=f"C{colour}", **line)
    low, high = np.asarray(c["ci_low"], dtype=np.float64), np.asarray(c["ci_high"], dtype=np.float64)
    ax.fill_between(x, low, high, color=f"C{colour}", alpha=0.2, linewidth=0)


def _draw_curves(
    ax: Any, s: dict[str, Any], metric: str, ylabel: str, title: str, note: str = "no finished runs yet"
) -> None:
    """Mean line and CI band per variant of one training curve (``note`` where no variant has a value)."""
    x = np.asarray(s["bin_ends"])
    drawn = False
    for i, v in enumerate(s["variants"]):
        c = s["curves"][metric][v]
        mean = np.asarray(c["mean"], dtype=np.float64)
        if not np.isfinite(mean).any():
            continue
        # Runs logged before a field existed have no curve of it: count the runs that do.
        n = max(c.get("n") or [0]) or len(s["table"][v]["seeds_finished"])
        _mean_band(ax, x, c, i, marker=".", label=f"{v} (n={n})")
        drawn = True
    ax.set(xlabel="training timesteps (env steps)", ylabel=ylabel, title=title, xlim=(0, s["budget"]))
    _legend_or_note(ax, drawn, note)


def plot_curve(s: dict[str, Any], path: Path) -> None:
    """``curve_velocity.png``: the curve metric vs timesteps, with the time-to-target thresholds."""
    fig, (ax,) = _figure()
    velocity = s["has_velocity"]
    ylabel = "mean forward velocity (m/s)" if velocity else "episode return, vanilla reward"
    periodic = s.get("curve_source") == "periodic evaluations"
    source = "periodic deterministic evaluations" if periodic else "training episodes"
    title = f"{s['env_id']}: {'velocity' if velocity else 'return'} ({source}), mean and 95% CI over seeds"
    _draw_curves(ax, s, ("eval/" if periodic else "") + s["curve_metric"], ylabel, title)
    for style, (fraction, target) in zip(("--", ":"), s.get("targets", {}).items(), strict=False):
        if target is not None and math.isfinite(target):
            label = f"{float(fraction):.0%} of {s['reference']}'s final"
            ax.axhline(target, color="grey", linestyle=style, linewidth=1, label=label)
            ax.legend(loc="best", fontsize="small")
    _save(fig, path)


def plot_terms(s: dict[str, Any], path: Path) -> None:
    """``terms.png``: training vanilla return, barrier return and barrier share per variant, three panels."""
    fig, (left, middle, right) = _figure(3)
    _draw_curves(left, s, "return_vanilla", "episode return, vanilla reward", f"{s['env_id']}: vanilla return")
    _draw_curves(middle, s, "return_barrier", "episode return, barrier term", f"{s['env_id']}: barrier return")
    _draw_curves(right, s, "barrier_share", "Σ |r_BF| / Σ |r_task| per episode",
                 f"{s['env_id']}: barrier share", note="no episode records barrier_share")  # fmt: skip
    lows = [as_float(x) for c in s["curves"]["barrier_share"].values() for x in c["ci_low"]]
    if any(math.isfinite(x) for x in lows) and all(x > 0 for x in lows if math.isfinite(x)):
        right.set_yscale("log")  # it falls by orders of magnitude as a policy learns to stay inside
    _save(fig, path)


def plot_violations(s: dict[str, Any], path: Path) -> None:
    """``violations.png``: fraction of steps outside the bounds per training episode."""
    fig, (ax,) = _figure()
    title = f"{s['env_id']}: bound violations in training"
    _draw_curves(ax, s, "violation_fraction", "fraction of steps outside the bounds", title)
    _save(fig, path)


def plot_energy_velocity(
    s: dict[str, Any], path: Path, x_field: str = "mean_velocity", y_field: str = "energy"
) -> None:
    """``energy_vs_velocity.png``: one point per evaluated run, eval mean velocity (or ``x_field``) vs eval energy."""
    labels = {
        "mean_velocity": "eval mean forward velocity (m/s)",
        "return_vanilla": "eval episode return (task reward)",
        "energy": "eval episode energy E = Σ dθ·τ (J)",
        "energy_abs": "eval episode energy |E| = Σ |dθ·τ| (J)",
    }
    fig, (ax,) = _figure()
    drawn = False
    for i, v in enumerate(s["variants"]):
        stats = s["table"][v]["eval"]
        seeds = list(stats[y_field]["per_seed"])
        x = [as_float(stats[x_field]["per_seed"][k]) for k in seeds]
        y = [as_float(stats[y_field]["per_seed"][k]) for k in seeds]
        if seeds:
            ax.scatter(x, y, color=f"C{i}", label=f"{v} (n={len(seeds)})", s=36)
            drawn = True
    matched = (s.get("paper") or {}).get("matched_velocity") or {}
    if x_field == "mean_velocity" and y_field == "energy" and matched.get("edges"):
        edges = np.asarray(matched["edges"])
        centres = (edges[1:] + edges[:-1]) / 2
        for i, v in enumerate(s["variants"]):
            energy = np.asarray((matched["variants"].get(v) or {}).get("energy", []), dtype=np.float64)
            if energy.size and np.isfinite(energy).any():
                label = f"{v}, binned ({matched['source']})"
                ax.plot(centres, energy, color=f"C{i}", linestyle="-", marker="x", label=label)
                drawn = True
    what = "velocity" if x_field == "mean_velocity" else "return"
    ax.set(xlabel=labels[x_field], ylabel=labels[y_field],
           title=f"{s['env_id']}: energy vs {what}: runs (dots), common velocity bins (lines)")  # fmt: skip
    _legend_or_note(ax, drawn, "no evaluated runs")
    _save(fig, path)


def plot_stabilise(s: dict[str, Any], path: Path) -> None:
    """``energy_to_stabilise.png``: energy to stabilise vs initial angle, mean and CI band per variant."""
    fig, (ax,) = _figure()
    drawn = False
    for i, v in enumerate(s["variants"]):
        c = s["stabilise"].get(v) or {}
        if not c.get("angles") or not np.isfinite(np.asarray(c["mean"], dtype=np.float64)).any():
            continue
        _mean_band(ax, np.asarray(c["angles"]), c, i, marker="o", label=f"{v} (n={c['runs']})")
        drawn = True
    ax.set(xlabel="initial pole angle (rad)", ylabel="energy to stabilise Σ |F·dx| (J)",
           title=f"{s['env_id']}: energy to stabilise (stabilised starts), mean and 95% CI")  # fmt: skip
    _legend_or_note(ax, drawn, "no evaluated runs")
    _save(fig, path)


def write_plots(s: dict[str, Any], out_dir: Path) -> list[Path]:
    """Write every plot of the report into ``out_dir``; return their paths."""

    def energy_vs_return(s: dict[str, Any], path: Path) -> None:
        plot_energy_velocity(s, path, x_field="return_vanilla", y_field="energy_abs")

    plots = {"energy_vs_velocity.png": plot_energy_velocity, "energy_to_stabilise.png": plot_stabilise,
             "energy_vs_return.png": energy_vs_return}  # fmt: skip
    second = (second_plot_name(s), plots[second_plot_name(s)])
    jobs = [("curve_velocity.png", plot_curve), second, ("terms.png", plot_terms), ("violations.png", plot_violations)]
    for name, plot in jobs:
        plot(s, out_dir / name)
    return [out_dir / name for name, _ in jobs]
