"""Markdown of a comparison report (``report.md``)."""

from __future__ import annotations

import math
import shlex
from pathlib import Path
from typing import Any

from bfc.evaluate.comparison import (
    BOOT_SEED,
    N_BINS,
    N_BOOT,
    _finite,
    _num,
    format_seeds,
    second_plot_name,
)

__all__ = ["render_report_markdown"]


def _fmt(x: Any) -> str:  # noqa: ANN401
    """A number for a table: 3 significant figures, thousands separators for large ones, ``–`` for none."""
    x = _num(x)
    if not math.isfinite(x):
        return "–"
    if abs(x) >= 1000:
        return f"{x:,.0f}"
    if abs(x) >= 0.1 or abs(x) < 1e-12:  # float noise (a std of equal values) reads as 0
        return f"{x:.2f}"
    return f"{x:.2g}"


def _fmt_interval(stat: dict[str, Any]) -> str:
    return f"{_fmt(stat['mean'])} [{_fmt(stat['ci_low'])}, {_fmt(stat['ci_high'])}]"


def _fmt_spread(stat: dict[str, Any]) -> str:
    if not stat["n"]:
        return "–"
    return _fmt(stat["mean"]) if stat["n"] < 2 else f"{_fmt(stat['mean'])} ± {_fmt(stat['std'])}"


def _cell(run: dict[str, Any]) -> str:
    """A status-table cell: finished plainly, everything else marked in bold."""
    if run["state"] == "finished":
        return "finished" if run["evaluated"] else "finished, **not evaluated**"
    if run["state"] == "running":
        return f"**running** {run['timesteps_done']}/{run['timesteps']}"
    return f"**{run['state']}**"


def _why(run: dict[str, Any]) -> str:
    return run["detail"].replace("|", "\\|").replace("\n", " ")


def _unfinished_section(s: dict[str, Any]) -> list[str]:
    """Every run left out of the statistics, by variant and seed: status, steps done, exit code, why."""
    runs = [(v, k, s["runs"][v][str(k)]) for v in s["variants"] for k in s["seeds"]]
    unfinished = [(v, k, r) for v, k, r in runs if r["state"] != "finished"]
    unevaluated = [(v, k, r) for v, k, r in runs if r["state"] == "finished" and not r["evaluated"]]
    lines: list[str] = []
    if unfinished:
        lines += ["", f"Runs that never finished ({len(unfinished)} of {len(runs)}; left out of every statistic):",
                  "", "| variant | seed | status | timesteps_done | exit code | attempts | why |",
                  "|---|---:|---|---:|---:|---:|---|"]  # fmt: skip
        for v, k, r in unfinished:
            steps = f"{r['timesteps_done']:,}/{r['timesteps'] or s['budget']:,}"
            code = "–" if r.get("exit_code") is None else str(r["exit_code"])
            attempts = "–" if r.get("attempts") is None else str(r["attempts"])
            lines.append(f"| {v} | {k} | **{r['state']}** | {steps} | {code} | {attempts} | {_why(r)} |")
    if unevaluated:
        lines += ["", "Finished but not evaluated (left out of the eval columns only):", ""]
        lines += [f"- `{v}/seed_{k}`: finished, {r['eval_note']}" for v, k, r in unevaluated]
    return lines


def _status_section(s: dict[str, Any]) -> list[str]:
    seeds = s["seeds"]
    head = "| variant | " + " | ".join(f"seed {k}" for k in seeds) + " | finished | wall time (s, mean) |"
    lines = ["## Runs", "", head, "|---" * (len(seeds) + 3) + "|"]
    for v in s["variants"]:
        runs = s["runs"][v]
        walls = _finite([r["wall_time_s"] for r in runs.values() if r["state"] == "finished"])
        done = sum(r["state"] == "finished" for r in runs.values())
        cells = [v, *(_cell(runs[str(k)]) for k in seeds), f"{done}/{len(seeds)}"]
        cells.append(_fmt(walls.mean() if walls.size else None))
        lines.append("| " + " | ".join(cells) + " |")
    lines += _unfinished_section(s)
    return lines


def _table_header(s: dict[str, Any]) -> tuple[list[str], list[str]]:
    ref = s["reference"]
    mode = s.get("mode", "velocity" if s["has_velocity"] else "stabilise")
    goal = "best velocity" if s["has_velocity"] else "best return"
    first = {
        "velocity": "rel. actuation coef.",
        "stabilise": "rel. energy to stabilise",
        "energy": "rel. energy per step (abs)",
    }
    heads = ["variant", "seeds (eval)", f"{first[mode]} [95% CI]", f"rel. time to {ref}'s {goal} [95% CI]",
             f"reached target ({ref})"]  # fmt: skip
    fields = {
        "velocity": ["mean_velocity"],
        "stabilise": ["energy_to_stabilise"],
        "energy": ["energy_abs_per_step", "length"],
    }[mode]
    heads += {
        "velocity": ["velocity (m/s)"],
        "stabilise": ["energy to stabilise (J)"],
        "energy": ["energy_abs per step (J)", "episode length"],
    }[mode]
    heads += ["energy E (J)", "energy_abs (J)", "return (vanilla)", "action change", "violation fraction"]
    return heads, [*fields, "energy", "energy_abs", "return_vanilla", "action_change", "violation_fraction"]


def _table_row(s: dict[str, Any], v: str, fields: list[str]) -> str:
    row = s["table"][v]
    rel, time = row[s["relative_key"]], row["relative_time"]
    n_seeds = len(s["seeds"])
    if v == s["reference"]:
        rel_cell, time_cell = "1 (reference)", "1 (reference)"
    else:
        rel_cell = _fmt_interval(rel) if rel["n"] and rel["reference_n"] else "–"
        time_cell = _fmt_interval(time) if time["reached"] and time["reference_reached"] else "not reached"
        time_cell = time_cell if time["n"] and time["reference_n"] else "–"
    reached = f"{time['reached']}/{time['n']} ({time['reference_reached']}/{time['reference_n']})"
    cells = [v, f"{len(row['seeds_evaluated'])}/{n_seeds}", rel_cell, time_cell, reached]
    cells += [_fmt_spread(row["eval"][f]) for f in fields]
    return "| " + " | ".join(cells) + " |"


def _table_section(s: dict[str, Any]) -> list[str]:
    heads, fields = _table_header(s)
    ref, metric = s["reference"], s["curve_metric"]
    lines = ["## Results", "", f"Relative columns: variant / {ref} (lower is better). Absolute columns: mean ± std "
             "over seeds of each run's mean over its deterministic eval episodes (95% CIs in summary.json).", "",
             "| " + " | ".join(heads) + " |", "|---" * len(heads) + "|"]  # fmt: skip
    lines += [_table_row(s, v, fields) for v in s["variants"]]
    unit = " m/s" if s["has_velocity"] else ""
    lines += ["", "- Energy: the paper's signed E = Σ dθ·τ over an eval episode (headline); |E| = Σ |dθ·τ|."]
    if s["has_velocity"]:
        lines.append("- Actuation coefficient: E / v² per eval episode (v its mean forward velocity), mean over "
                     f"episodes, then over seeds; relative = variant mean / {ref} mean.")  # fmt: skip
    elif s.get("mode") == "energy":
        lines.append("- The env has no forward velocity to normalise by, so the relative column compares the eval "
                     "energy per step Σ |dθ·τ| / episode length (episodes that fall early spend less in all): "
                     f"variant mean / {ref} mean over seeds (the paper's Go1 figure: 78% of vanilla's "
                     "energy).")  # fmt: skip
    else:
        lines.append("- The env has no forward velocity, so the energy column is the energy to stabilise: Σ |F·dx| "
                     "(J) from each initial pole angle until stabilised, mean over the angles the run stabilised; "
                     f"relative = variant mean / {ref} mean over seeds.")  # fmt: skip
    lines += [
        f"- Time: learning curve of training-episode `{metric}` in {N_BINS} bins over [0, {s['budget']:,}] steps "
        f"(mean per bin, forward-filled). Target = best bin of {ref}'s mean curve = {_fmt(s['target'])}{unit} "
        f"(at {_fmt(s['target_at'])} steps). A run's time = first bin end where its own curve reaches the target; "
        f"relative = mean over the seeds that reached it / the same for {ref}. Reached: variant (and {ref}) seeds "
        "that reached it, of the finished ones.",
        f"- 95% CIs: percentile bootstrap over seeds, variant and {ref} resampled independently, {N_BOOT:,} "
        f"resamples, Generator seed {BOOT_SEED}.",
    ]
    return lines


def _plots_section(s: dict[str, Any]) -> list[str]:
    second = second_plot_name(s)
    titles = {"curve_velocity.png": f"Learning curve ({s['curve_metric']})", second: second[:-4].replace("_", " "),
              "terms.png": "Reward terms", "violations.png": "Bound violations"}  # fmt: skip
    lines = ["## Plots", ""]
    for name in ("curve_velocity.png", second, "terms.png", "violations.png"):
        lines += [f"![{titles[name]}]({name})", ""]
    return lines


def render_report_markdown(s: dict[str, Any]) -> str:
    """The text of ``report.md`` from :func:`build_summary`'s result."""
    spec = s["spec"] or "?"
    lines = [f"# bfc comparison: {s['env_id'] or 'unknown env'}, spec `{Path(spec).name}`", "",
             "Produced by:", "", "```sh", s["command"], f"bfc report {shlex.quote(s['dir'])}", "```", "",
             f"- Spec: `{spec}`", f"- Algorithm: {s['algo'] or '?'}",
             f"- Budget: {s['budget']:,} env steps per run"
             + ("" if s["compare"].get("timesteps") else " (the spec's; no --timesteps)"),
             f"- Seeds: {format_seeds(s['seeds'])} ({len(s['seeds'])} per variant)",
             f"- Variants: {', '.join(s['variants'])} (reference: {s['reference']})", ""]  # fmt: skip
    lines += _status_section(s) + [""] + _table_section(s) + [""] + _plots_section(s)
    lines += ["## Versions", "", "| package | version |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in s["versions"].items()] or ["| (no run.json) | |"]
    return "\n".join(lines) + "\n"
