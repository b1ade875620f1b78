"""What ``bfc sweep`` writes about its points: ``ranking.md`` and the heatmap (or per-parameter) plot."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bfc.experiment.sweep_grid import Value, format_value, value_order
from bfc.store.atomic import atomic_write_text, durable_save

__all__ = ["plot_sweep", "write_ranking"]


def _num(value: float | None, digits: int = 4) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def _mean_std(stats: dict[str, Any]) -> str:
    if stats["mean"] is None:
        return "-"
    return _num(stats["mean"]) + (f" ± {_num(stats['std'], 3)}" if stats["n"] > 1 else "")


_CONTEXT = {"return_vanilla": "return (task)", "energy_abs": "energy (abs)", "violation_fraction": "violation fraction"}
"""Columns shown beside the ranking metric (the metric itself is not repeated)."""


def _unfinished_runs(ranked: list[dict[str, Any]], request: dict[str, Any]) -> list[str]:
    """Every run that is not in the ranking, by point and seed: status, steps done, exit code, attempts, error."""
    runs = [(p["name"], r) for p in ranked for r in p["runs"]]
    unfinished = [(name, r) for name, r in runs if r["status"] != "finished"]
    if not unfinished:
        return []
    lines = ["", f"Runs that did not finish ({len(unfinished)} of {len(runs)}; not in the ranking):", "",
             "| point | seed | status | timesteps_done | exit code | attempts | error |",
             "|---|---:|---|---:|---:|---:|---|"]  # fmt: skip
    for name, r in unfinished:
        budget = r.get("timesteps") or request.get("timesteps")
        steps = f"{r.get('timesteps_done') or 0:,}/" + (f"{budget:,}" if budget else "?")
        code, attempts = (("–" if r.get(k) is None else str(r[k])) for k in ("exit_code", "attempts"))
        error = (r.get("error") or "").replace("|", "\\|")
        lines.append(f"| `{name}` | {r['seed']} | **{r['status']}** | {steps} | {code} | {attempts} | {error} |")
    return lines


def write_ranking(out: Path, ranked: list[dict[str, Any]], request: dict[str, Any]) -> Path:
    """Write ``<out>/ranking.md``: rank, values, metric mean ± std, eval energy, violations, seeds, failures.

    Below the table, every run that did not finish (failed, evaluation failed, never ran) is listed by point
    and seed with its status, steps done and exit code.

    Returns:
        The path written.
    """
    metric, keys = request["metric"], list(request["params"])
    context = [c for c in _CONTEXT if c != metric]  # the task return and energy always shown beside the metric
    better = "lower" if request["minimize"] else "higher"
    budget = request["timesteps"] or "the spec's"
    lines = [
        f"# Sweep of {Path(request['spec']).name}",
        "",
        f"Ranked by the eval mean of `{metric}` ({better} is better) over deterministic episodes, "
        f"mean ± std over seeds {', '.join(map(str, request['seeds']))}; {budget} timesteps per run.",
        "",
        "Grid: " + "; ".join(f"`{k}` = {', '.join(map(format_value, vs))}" for k, vs in request["params"].items()),
        "",
        "| rank | " + " | ".join(f"`{k}`" for k in keys)
        + f" | {metric} | " + " | ".join(_CONTEXT[c] for c in context) + " | seeds finished | failures |",
        "|---:|" + "---:|" * (len(keys) + 1 + len(context)) + "---:|---|",
    ]  # fmt: skip
    for point in ranked:
        failures = "; ".join(f"seed {r['seed']}: {r['error']}" for r in point["runs"] if r["error"])
        status = point["status"]
        missing = "n/a" if status == "finished" else status  # finished, but the metric has no value (NaN)
        metric_text = _mean_std(point["metric"]) if point["metric"]["mean"] is not None else f"*{missing}*"
        cells = [
            str(point["rank"]) if point["rank"] else "-",
            *(format_value(point["values"][k]) for k in keys),
            metric_text,
            *(_mean_std(point["summary"][c]) if c in point["summary"] else "-" for c in context),
            f"{point['n_finished']}/{len(point['runs'])}",
            failures.replace("|", "\\|") or "",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += _unfinished_runs(ranked, request)
    path = out / "ranking.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


def _log_spaced(values: Sequence[Value]) -> bool:
    if any(isinstance(v, str) for v in values):  # words (hdot, weight auto): a categorical axis
        return False
    return min(values) > 0 and max(values) / min(values) > 10


def _has_words(points: Sequence[dict[str, Any]], key: str) -> bool:
    return any(isinstance(p["values"][key], str) for p in points)


def _tick(value: Value, log: bool) -> str:
    if log:
        exponent = math.log10(value)
        if abs(exponent - round(exponent)) < 1e-9:
            return f"$10^{{{round(exponent)}}}$"
        mantissa, exp10 = f"{value:.2e}".split("e")
        return f"${float(mantissa):g}\\times10^{{{int(exp10)}}}$"
    return format_value(value)


def _save_figure(fig: Any, path: Path) -> None:
    """Save a matplotlib figure as PNG (cropped to its content), durably and atomically."""
    durable_save(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight"), unique_tmp=True)


def plot_sweep(out: Path, ranked: list[dict[str, Any]], request: dict[str, Any]) -> Path:
    """Write ``heatmap.png`` (exactly two parameters vary) or ``sweep.png`` (one varies, or a bar chart by rank).

    Returns:
        The path written.
    """
    import matplotlib as mpl
    from matplotlib.figure import Figure

    metric, minimize = request["metric"], request["minimize"]
    varying = [k for k, vs in request["params"].items() if len(vs) > 1]
    label = f"{metric} ({'lower' if minimize else 'higher'} is better)"
    fig = Figure(figsize=(7.0, 5.5))
    ax = fig.subplots()
    if len(varying) == 2:
        path = out / "heatmap.png"
        (xk, xs), (yk, ys) = ((k, request["params"][k]) for k in varying)
        grid = np.full((len(ys), len(xs)), np.nan)
        by_cell = {}
        for point in ranked:
            j, i = xs.index(point["values"][xk]), ys.index(point["values"][yk])
            by_cell[i, j] = point
            if point["metric"]["mean"] is not None:
                grid[i, j] = point["metric"]["mean"]
        cmap = mpl.colormaps["viridis_r" if minimize else "viridis"].with_extremes(bad="lightgrey")
        image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", cmap=cmap, aspect="auto")
        fig.colorbar(image, ax=ax, label=label)
        for (i, j), point in by_cell.items():
            stats = point["metric"]
            if stats["mean"] is None:
                text, color = point["status"], "black"
            else:
                text = _num(stats["mean"], 3) + (f"\n± {_num(stats['std'], 2)}" if stats["n"] > 1 else "")
                r, g, b, _ = cmap(image.norm(stats["mean"]))
                color = "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"
            weight = "bold" if point["rank"] == 1 else "normal"
            ax.text(j, i, text, ha="center", va="center", color=color, fontsize=9, fontweight=weight)
        for axis, key, values in ((ax.xaxis, xk, xs), (ax.yaxis, yk, ys)):
            log = _log_spaced(values)
            axis.set_ticks(range(len(values)), labels=[_tick(v, log) for v in values])
            axis.set_label_text(key + (" (log-spaced)" if log else ""))
        ax.set_title(f"sweep: eval {metric}, mean over seeds")
    elif len(varying) == 1:
        path = out / "sweep.png"
        key = varying[0]
        done = [p for p in ranked if p["metric"]["mean"] is not None]
        done.sort(key=lambda p: value_order(p["values"][key]))
        # A key with words (hdot, weight auto) plots on a categorical axis, in value order.
        xs = [p["values"][key] if not _has_words(done, key) else format_value(p["values"][key]) for p in done]
        ax.errorbar(xs, [p["metric"]["mean"] for p in done], yerr=[p["metric"]["std"] for p in done],
                    marker="o", capsize=3)  # fmt: skip
        if xs and _log_spaced(xs):
            ax.set_xscale("log")
        failed = [format_value(p["values"][key]) for p in ranked if p["metric"]["mean"] is None]
        ax.set_xlabel(key)
        ax.set_ylabel(label)
        ax.set_title(f"sweep over {key}" + (f" (no result at {', '.join(failed)})" if failed else ""))
        ax.grid(alpha=0.3)
    else:
        path = out / "sweep.png"
        done = [p for p in ranked if p["metric"]["mean"] is not None]
        positions = np.arange(len(done))[::-1]
        ax.barh(positions, [p["metric"]["mean"] for p in done], xerr=[p["metric"]["std"] for p in done], capsize=3)
        ax.set_yticks(positions, labels=[f"#{p['rank']} {p['name']}" for p in done], fontsize=7)
        ax.set_xlabel(label)
        ax.set_title(f"sweep: {len(done)} of {len(ranked)} points ranked")
    path.parent.mkdir(parents=True, exist_ok=True)
    _save_figure(fig, path)
    other = out / ("sweep.png" if path.name == "heatmap.png" else "heatmap.png")
    other.unlink(missing_ok=True)  # left by an earlier sweep of other parameters into the same directory
    return path
