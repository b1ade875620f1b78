"""Markdown of a comparison report (``report.md``)."""

from __future__ import annotations

import math
import shlex
from pathlib import Path
from typing import Any

from bfc.experiment.labels import display_path, format_seeds, second_plot_name
from bfc.experiment.statistics import BOOT_SEED, N_BINS, N_BOOT, as_float, finite_values

__all__ = ["render_report_markdown"]


def _fmt(x: Any) -> str:
    """A number for a table: 3 significant figures, thousands separators for large ones, ``–`` for none."""
    x = as_float(x)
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
        walls = finite_values([r["wall_time_s"] for r in runs.values() if r["state"] == "finished"])
        done = sum(r["state"] == "finished" for r in runs.values())
        cells = [v, *(_cell(runs[str(k)]) for k in seeds), f"{done}/{len(seeds)}"]
        cells.append(_fmt(walls.mean() if walls.size else None))
        lines.append("| " + " | ".join(cells) + " |")
    lines += _unfinished_section(s)
    return lines


def _table_header(s: dict[str, Any]) -> tuple[list[str], list[str]]:
    ref = s["reference"]
    mode = s.get("mode", "velocity" if s["has_velocity"] else "stabilise")
    first = {
        "velocity": "rel. actuation coef., pooled",
        "stabilise": "rel. energy to stabilise, common starts",
        "energy": "rel. energy per step (abs)",
    }
    if mode == "energy" and (s.get("paper") or {}).get("matched_tracking"):
        first["energy"] = "rel. energy per step at matched tracking"
    heads = ["variant", "seeds (eval)", f"{first[mode]} [95% CI]"]
    heads += {"velocity": ["rel. actuation coef., per-episode mean [95% CI]"],
              "stabilise": ["starts stabilised (runs)"], "energy": []}[mode]  # fmt: skip
    heads += [f"rel. time to {float(f):.0%} of {ref}'s final [95% CI] (seeds reached)" for f in s["targets"]]
    fields = {
        "velocity": ["mean_velocity"],
        "stabilise": ["energy_to_stabilise"],
        "energy": ["energy_abs_per_step", "length"],
    }[mode]
    heads += {
        "velocity": ["velocity (m/s)"],
        "stabilise": ["energy to stabilise, own stabilised starts (J)"],
        "energy": ["energy_abs per step (J)", "episode length"],
    }[mode]
    heads += ["energy E (J)", "energy_abs (J)", "return (vanilla)", "return (barrier)", "barrier share",
              "action change", "violation fraction"]  # fmt: skip
    return heads, [*fields, "energy", "energy_abs", "return_vanilla", "return_barrier", "barrier_share",
                   "action_change", "violation_fraction"]  # fmt: skip


def _time_cell(s: dict[str, Any], v: str, fraction: str) -> str:
    t = s["table"][v]["time_to_target"][fraction]
    ref = s["table"][s["reference"]]["time_to_target"][fraction]
    counts = f"({t['reached']}/{t['n']}; {s['reference']} {ref['reached']}/{ref['n']})"
    if v == s["reference"]:
        return f"1 (reference) ({t['reached']}/{t['n']})"
    if not t["reached"]:
        return f"not reached {counts}"
    if not ref["reached"]:
        return f"{s['reference']} did not reach it {counts}"
    return f"{_fmt_interval(t['relative'])} {counts}"


def _table_row(s: dict[str, Any], v: str, fields: list[str]) -> str:
    row = s["table"][v]
    mode = s.get("mode", "velocity" if s["has_velocity"] else "stabilise")
    head, legacy = row["headline"], row[s["relative_key"]]
    n_seeds = len(s["seeds"])
    if v == s["reference"]:
        rel_cell = "1 (reference)"
    elif mode == "stabilise" and not head.get("common_starts"):
        rel_cell = "– (no start stabilised by every run of both)"
    else:
        rel_cell = _fmt_interval(head) if head["n"] and head["reference_n"] else "–"
    cells = [v, f"{len(row['seeds_evaluated'])}/{n_seeds}", rel_cell]
    if mode == "velocity":
        cells.append("1 (reference)" if v == s["reference"] else
                     _fmt_interval(legacy) if legacy["n"] and legacy["reference_n"] else "–")  # fmt: skip
    elif mode == "stabilise":
        st = s["paper"]["stabilised_starts"].get(v)
        if st and st["starts"]:
            cells.append(f"{st['stabilised']}/{st['starts']} = {st['fraction']:.0%} ({st['runs']})")
        else:
            cells.append("– (no evaluated run)")
    cells += [_time_cell(s, v, f) for f in s["targets"]]
    evaluated = len(row["seeds_evaluated"])
    for f in fields:
        stat = row["eval"][f]
        partial = 0 < stat["n"] < evaluated  # a field older evals lack: say over how many seeds it is
        cells.append(_fmt_spread(stat) + (f" ({stat['n']} of {evaluated} seeds)" if partial else ""))
    return "| " + " | ".join(cells) + " |"


def _recovered_lines(s: dict[str, Any]) -> list[str]:
    """CartPole: per variant the angles every start up to which recovered and stabilised, and the window energy."""
    lines = []
    ref = s["reference"]
    for v in s["variants"]:
        st = s["paper"]["stabilised_starts"].get(v) or {}
        if not st.get("runs"):
            continue
        strict = ", ".join(f"{math.degrees(a):.0f}°" for a in st.get("stabilised_angle") or [])
        line = f"- {v}: per run, the largest start angle up to which every start stabilised: {strict}"
        if st.get("recovered_angle") is not None:
            up = ", ".join(f"{math.degrees(a):.0f}°" for a in st["recovered_angle"])
            line += (f"; recovered (the pole still up at the end of the window, stabilised or not): {up}; "
                     f"starts recovered {st['recovered']}/{st['starts']}")  # fmt: skip
            window = st.get("relative_window_energy") or {}
            common = st.get("common_recovered_angles") or []
            if v != ref and common:
                line += (f"; energy over the whole window Σ |F·ẋ'·τ| over the {len(common)} start(s) every run of "
                         f"both recovered, {v} / {ref}: {_fmt_interval(window)}")  # fmt: skip
        if v != ref:
            line += _learned_text(st, v, ref, "recovered", "relative_window_energy", "common_recovered_angles")
            line += _learned_text(st, v, ref, "stabilised", "relative_energy", "common_angles")
        lines.append(line + ".")
    return lines


def _learned_text(st: dict[str, Any], v: str, ref: str, flags: str, relative_key: str, common_key: str) -> str:
    """The ``_learned`` comparison of :func:`bfc.experiment.paper_metrics.stabilised_starts`, where it exists."""
    interval, common = st.get(f"{relative_key}_learned"), st.get(f"{common_key}_learned")
    if not interval:
        return ""
    runs = f"{v} {interval.get('n')}, {ref} {interval.get('reference_n')}"
    what = "energy over the whole window" if flags == "recovered" else "energy to stabilise"
    if not common:
        return f"; over only the runs that {flags} at least one start ({runs}): no start common to all of them"
    return (f"; over only the runs that {flags} at least one start ({runs}), {what} over the {len(common)} "
            f"start(s) every one of them {flags}, {v} / {ref}: {_fmt_interval(interval)}")  # fmt: skip


def _matched_section(s: dict[str, Any]) -> list[str]:
    matched = (s.get("paper") or {}).get("matched_velocity")
    if not matched:
        return []
    lines = ["", f"### Energy at matched velocity ({matched['source']})", ""]
    if not matched.get("edges"):
        return lines + [f"Not computed: {matched.get('note', 'no points')}."]
    edges = matched["edges"]
    bins = [f"{edges[k]:.2f}–{edges[k + 1]:.2f}" for k in range(len(edges) - 1)]
    lines += ["Mean episode energy E (J) of the points in each common velocity bin (m/s), points in brackets; "
              f"relative = mean over shared bins of variant / {s['reference']}.", "",
              "| variant | " + " | ".join(bins) + " | relative [95% CI] |", "|---" * (len(bins) + 2) + "|"]  # fmt: skip
    for v in s["variants"]:
        m = matched["variants"].get(v)
        if not m:
            continue
        cells = [f"{_fmt(e)} ({n})" for e, n in zip(m["energy"], m["points"], strict=True)]
        rel = "1 (reference)" if v == s["reference"] else _fmt_interval(m["relative"])
        lines.append(f"| {v} | " + " | ".join(cells) + f" | {rel} |")
    return lines


def _seed_table_head(first: list[str], seeds: list[int], last: str) -> list[str]:
    """Head and rule of a table with a column per seed between ``first`` columns and a ``last`` one."""
    heads = [*first, *(f"seed {k}" for k in seeds), last]
    return ["| " + " | ".join(heads) + " |", "|---" * len(heads) + "|"]


def _fmt_steps(t: float) -> str:
    """An env step count as read off a learning curve's bin end: ``2.62M``, ``97.5k``."""
    return f"{t / 1e6:.2f}M" if t >= 1e6 else f"{t / 1e3:.1f}k" if t >= 1e3 else f"{t:.0f}"


def _order(t: float, base: float) -> int:
    """-1, 0 or 1: ``t`` came before, in the same bin as, or after ``base`` (NaN: never reached, the latest)."""
    t, base = (x if math.isfinite(x) else math.inf for x in (t, base))
    return (t > base) - (t < base)


def _time_per_seed_section(s: dict[str, Any]) -> list[str]:
    """Each run's time to each target, and whether it came before the same seed's reference run's."""
    ref, targets = s["reference"], s.get("targets") or {}
    times = {v: (s["table"].get(v) or {}).get("time_to_target") or {} for v in s["variants"]}
    seeds = sorted({int(k) for per in times.values() for t in per.values() for k in t.get("per_seed") or {}})
    if not seeds or not targets:
        return []
    unit = " m/s" if s.get("curve_metric") == "mean_velocity" else ""
    lines = ["", f"### Time to target per seed (`{s['curve_metric']}`)", "",
             f"The bin end at which each run's own curve first reaches the target (a fraction of {ref}'s final "
             f"value: {', '.join(f'{float(f):.0%} = {_fmt(t)}{unit}' for f, t in targets.items())}). The last "
             f"column counts the seeds where the run got there before / in the same bin as / after the {ref} run "
             "of the same seed (never reaching it is the latest), of those with both runs finished.", "",
             *_seed_table_head(["variant", "target"], seeds, f"before / same / after its seed's {ref}")]  # fmt: skip
    for fraction in targets:
        ref_times = (times.get(ref, {}).get(fraction) or {}).get("per_seed") or {}
        for v in s["variants"]:
            own = (times[v].get(fraction) or {}).get("per_seed")
            if not own:
                continue
            cells, order = [], []
            for k in seeds:
                if str(k) not in own:
                    cells.append("–")
                    continue
                t = as_float(own[str(k)])
                cells.append(_fmt_steps(t) if math.isfinite(t) else "not reached")
                if v != ref and str(k) in ref_times:
                    order.append(_order(t, as_float(ref_times[str(k)])))
            count = "–" if v == ref else f"{order.count(-1)} / {order.count(0)} / {order.count(1)}"
            lines.append(f"| {v} | {float(fraction):.0%} | " + " | ".join(cells) + f" | {count} |")
    return lines


def _share_over_training_section(s: dict[str, Any]) -> list[str]:
    """The barrier's share of the task reward's magnitude in training: the first, middle and last curve bins."""
    curves = (s.get("curves") or {}).get("barrier_share") or {}
    bins = (0, N_BINS // 2 - 1, N_BINS - 1)
    rows = []
    for v in s["variants"]:
        c = curves.get(v)
        if not c or not any(math.isfinite(as_float(m)) for m in c["mean"]):
            continue
        cells = [_fmt_interval({k: c[k][b] for k in ("mean", "ci_low", "ci_high")}) for b in bins]
        rows.append(f"| {v} | {max(c['n'])} | " + " | ".join(cells) + " |")
    if not rows:
        return []
    ends = [0.0, *s["bin_ends"]]  # bin b covers (ends[b], ends[b + 1]]
    heads = [f"{_fmt_steps(ends[b])}–{_fmt_steps(ends[b + 1])} steps" for b in bins]
    return ["", "### Barrier share over training", "",
            "Σ |r_BF| / Σ |r_task| of each training episode, the share `weight: auto` sets to its target under random "
            "actions: mean [95% CI] over seeds of each run's mean over the episodes in the first, middle and last of "
            f"the {N_BINS} curve bins; n counts the runs whose episodes record it (`terms.png` draws every bin).", "",
            "| variant | n | " + " | ".join(heads) + " |", "|---" * (len(heads) + 2) + "|", *rows]  # fmt: skip


def _per_seed_section(s: dict[str, Any]) -> list[str]:
    """Each run's pooled actuation coefficient, and its ratio to the same seed's reference run."""
    pooled = (s.get("paper") or {}).get("pooled_actuation")
    if not pooled:
        return []
    ref = s["reference"]
    ref_seeds = pooled.get(ref, {}).get("per_seed", {})
    seeds = sorted({int(k) for v in s["variants"] for k in pooled.get(v, {}).get("per_seed", {})})
    if not seeds:
        return []
    lines = ["", "### Actuation coefficient per seed (eval episodes)", "",
             "Each run's own mean E / mean v² over its eval episodes; in brackets, the ratio to the "
             f"{ref} run of the same seed. The last column counts the seeds whose ratio is below 1 (lower is "
             "better), of those with both runs.", "",
             *_seed_table_head(["variant"], seeds, f"below its seed's {ref}")]  # fmt: skip
    for v in s["variants"]:
        own = pooled.get(v, {}).get("per_seed")
        if not own:
            continue
        cells, ratios = [], []
        for k in seeds:
            value, base = as_float(own.get(str(k))), as_float(ref_seeds.get(str(k)))
            ratio = value / base if v != ref and math.isfinite(value) and math.isfinite(base) and base else math.nan
            if math.isfinite(ratio):
                ratios.append(ratio)
            cells.append(_fmt(value) + (f" ({ratio:.2f})" if math.isfinite(ratio) else ""))
        count = "–" if v == ref else f"{sum(r < 1 for r in ratios)} of {len(ratios)}"
        lines.append(f"| {v} | " + " | ".join(cells) + f" | {count} |")
    return lines


_TRACKED = {
    "forward_velocity": ("v_x (m/s)", "abs(v_x − c_x)", "mean |v_x − c_x|", "(v_x, v_y, yaw rate)"),
    "attitude": ("(roll, pitch) (rad)", "abs((roll, pitch) − c)", "mean |(roll, pitch) − (c_roll, c_pitch)|",
                 "(roll, pitch, yaw rate)"),
    "height": ("height (m)", "abs(z − c)", "mean |z − c_height|", "(height, 0, 0)"),
}  # fmt: skip
"""Per tracked quantity: the tracked column's head, the error column's head, the error in prose, the command."""


def _tracking_section(s: dict[str, Any]) -> list[str]:
    tracking = (s.get("paper") or {}).get("matched_tracking")
    if not tracking:
        return []
    ref, tol = s["reference"], tracking.get("tolerance")
    quantity, unit = tracking.get("quantity", "forward_velocity"), tracking.get("unit", "m/s")
    value_head, error_head, error_text, command_text = _TRACKED[quantity]
    lines = ["", "### Energy at matched tracking (fixed commands)", "",
             f"`bfc evaluate`'s tracking protocol: one env per command {command_text}, no randomisation, 2 s to "
             f"settle, then 10 s measured. A run *tracks* a command when it does not fall and its {error_text} "
             f"≤ {_fmt(tol)} {unit}; the other columns average the runs that track (tracking/runs). Relative energy "
             f"= energy per step / {ref}'s, 95% CI over runs.", "",
             f"| variant | command | tracking/runs (fell) | {value_head} | {error_head} | energy per step (J) | J/m | "
             "action change | max abs(action) | violation fraction | relative energy [95% CI] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for v in s["variants"]:
        entry = tracking["variants"].get(v)
        if not entry:
            continue
        for command, c in entry["commands"].items():
            rel = "1 (reference)" if v == ref else _fmt_interval(c["relative_energy"])
            tracked = c.get("tracked")
            value = _fmt(c["mean_forward_velocity"]) if quantity == "forward_velocity" or not tracked else (
                ", ".join(_fmt(x) for x in tracked))  # fmt: skip
            lines.append(
                f"| {v} | {command} | {c['tracking']}/{c['runs']} ({c['fell']}) | {value} "
                f"| {_fmt(c['matched_error'])} | {_fmt(c['energy_abs_per_step'])} | {_fmt(c['energy_per_meter'])} "
                f"| {_fmt(c['action_change'])} | {_fmt(c['action_max'])} | {_fmt(c['violation_fraction'])} | {rel} |"
            )
    lines.append("")
    for v in s["variants"]:
        entry = tracking["variants"].get(v)
        if entry and v != ref:
            rel = entry["relative"]
            shared = ", ".join(rel.get("commands") or []) or "none"
            lines.append(f"- {v} / {ref}, mean over the commands both track ({shared}): {_fmt_interval(rel)}.")
    return lines


def _table_section(s: dict[str, Any]) -> list[str]:
    heads, fields = _table_header(s)
    ref, metric = s["reference"], s["curve_metric"]
    mode = s.get("mode", "velocity" if s["has_velocity"] else "stabilise")
    lines = ["## Results", "", f"Relative columns: variant / {ref} (lower is better). Absolute columns: mean ± std "
             "over seeds of each run's mean over its deterministic eval episodes (95% CIs in summary.json).", "",
             "| " + " | ".join(heads) + " |", "|---" * len(heads) + "|"]  # fmt: skip
    lines += [_table_row(s, v, fields) for v in s["variants"]]
    unit = " m/s" if s.get("curve_metric") == "mean_velocity" else ""
    lines += ["", "- Energy: the paper's signed E = Σ dθ·τ over an eval episode (headline); |E| = Σ |dθ·τ|.",
              "- Return (barrier): Σ r_BF over an eval episode under the variant's own spec; for "
              f"{ref}, which does not train on it, under the barrier of the spec given to `bfc compare`. Against "
              "the task return it shows how much the barrier weighs; a shaped variant with that same barrier "
              f"that scores no higher on it than {ref} has not learned to stay where the barrier pays.",
              "- Barrier share: Σ |r_BF| / Σ |r_task| over an eval episode, the per-step magnitude `weight: auto` "
              "sets to its target under random actions, measured where the trained policy goes (– for evals "
              "written before bfc recorded it, and a seed count where only some runs have it)."]  # fmt: skip
    if mode == "velocity":
        lines.append("- Actuation coefficient, pooled: mean E / mean v² over all eval episodes of a variant (v an "
                     f"episode's mean forward velocity); relative = variant / {ref}, CI by resampling runs. The "
                     "per-episode mean of E / v² stays as a secondary column: one slow episode rules it.")  # fmt: skip
    elif mode == "energy" and (s.get("paper") or {}).get("matched_tracking"):
        lines.append("- The relative column is the energy per step Σ |dθ·τ| at fixed commands, over the runs "
                     "that track each command, mean over the commands both variants track (see 'Energy at matched "
                     f"tracking' below; the paper's Go1 figure: 78% of {ref}'s energy). The absolute columns are "
                     "the eval episodes' (random commands; an episode that falls early spends less).")  # fmt: skip
    elif mode == "energy":
        lines.append("- The env has no forward velocity to normalise by, so the relative column compares the eval "
                     "energy per step Σ |dθ·τ| / episode length (episodes that fall early spend less in all): "
                     f"variant mean / {ref} mean over seeds (the paper's Go1 figure: 78% of vanilla's "
                     "energy).")  # fmt: skip
    else:
        lines.append("- The env has no forward velocity, so the energy column is the energy to stabilise: Σ |F·ẋ'·τ| "
                     "(J) from each initial pole angle until stabilised. The "
                     "relative column compares it only over the starts that every evaluated run of the variant and "
                     f"of {ref} stabilised; 'starts stabilised' counts every (run, start) pair, so a run that "
                     "failed is never dropped. The absolute column averages each run over its own stabilised "
                     "starts.")  # fmt: skip
        lines += _recovered_lines(s)
    targets = ", ".join(f"{float(f):.0%}: {_fmt(t)}{unit}" for f, t in s["targets"].items())
    lines += [
        f"- Time: learning curve of `{metric}` from {s.get('curve_source', 'training episodes')} in {N_BINS} bins "
        f"over [0, {s['budget']:,}] steps (mean per bin, forward-filled). Targets = fractions of {ref}'s final "
        f"value (last bin of its mean curve): {targets}. A run's time = first bin end where its own curve reaches "
        f"the target; relative = mean over the seeds that reached it / the same for {ref}; (reached/n) counts the "
        "seeds of the finished ones.",
        f"- 95% CIs: percentile bootstrap over seeds, variant and {ref} resampled independently, {N_BOOT:,} "
        f"resamples (2,000 for the pooled and binned statistics), Generator seed {BOOT_SEED}.",
    ]
    return (
        lines
        + _per_seed_section(s)
        + _time_per_seed_section(s)
        + _matched_section(s)
        + _tracking_section(s)
        + _share_over_training_section(s)
    )


def _plots_section(s: dict[str, Any]) -> list[str]:
    second = second_plot_name(s)
    titles = {"curve_velocity.png": f"Learning curve ({s['curve_metric']})", second: second[:-4].replace("_", " "),
              "terms.png": "Reward terms", "violations.png": "Bound violations"}  # fmt: skip
    lines = ["## Plots", ""]
    for name in ("curve_velocity.png", second, "terms.png", "violations.png"):
        lines += [f"![{titles[name]}]({name})", ""]
    return lines


def _arms_note(compare: dict[str, Any]) -> str:
    """``; the quadratic arm from `q.yaml`, as written`` per ``--arm`` (each kernel at its own delta)."""
    arms = compare.get("arms") or {}
    return "".join(f"; the {kernel} arm from `{display_path(arm)}`, as written" for kernel, arm in arms.items())


def _report_command(s: dict[str, Any]) -> str:
    """``bfc report DIR``, with the ``--variants``/``--seeds`` it was drawn with when they were given."""
    selection = s["compare"].get("selection")
    cmd = ["bfc", "report", s["dir"]]
    if selection is not None and not selection.get("recorded"):  # a recorded one is redrawn by `bfc report DIR`
        cmd += ["--variants", ",".join(s["variants"]), "--seeds", format_seeds(s["seeds"])]
    return shlex.join(cmd)


def _selection_note(compare: dict[str, Any]) -> list[str]:
    """The line saying a report covers other runs than the last compare listed (empty without a selection)."""
    selection = compare.get("selection")
    if selection is None:
        return []
    listed = f"variants {', '.join(selection['listed_variants'])}, seeds {format_seeds(selection['listed_seeds'])}"
    specs = "".join(f"; the {v} runs trained from `{name}` (their run.json)"
                    for v, name in (selection.get("spec_files") or {}).items())  # fmt: skip
    how = "`bfc compare --report-variants`" if selection.get("recorded") else "`bfc report --variants/--seeds`"
    return [f"- Selection: drawn over the variants and seeds above ({how}); the last "
            f"`bfc compare` into this directory, the first command above, listed {listed}{specs}"]  # fmt: skip


def render_report_markdown(s: dict[str, Any]) -> str:
    """The text of ``report.md`` from :func:`build_summary`'s result."""
    spec = s["spec"] or "?"
    lines = [f"# bfc comparison: {s['env_id'] or 'unknown env'}, spec `{Path(spec).name}`", "",
             "Produced by:", "", "```sh", s["command"], _report_command(s), "```", "",
             f"- Spec: `{spec}`" + _arms_note(s["compare"]),
             f"- Algorithm: {s['algo'] or '?'}",
             f"- Budget: {s['budget']:,} env steps per run"
             + ("" if s["compare"].get("timesteps") else " (the spec's; no --timesteps)"),
             f"- Seeds: {format_seeds(s['seeds'])} ({len(s['seeds'])} per variant)",
             f"- Variants: {', '.join(s['variants'])} (reference: {s['reference']})",
             *_selection_note(s["compare"]), ""]  # fmt: skip
    lines += _status_section(s) + [""] + _table_section(s) + [""] + _plots_section(s)
    lines += ["## Versions", "", "| package | version |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in s["versions"].items()] or ["| (no run.json) | |"]
    return "\n".join(lines) + "\n"
