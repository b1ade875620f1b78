"""One table for a delta screen that was run as several ``bfc compare`` / ``bfc sweep`` directories.

``results/queue.sh`` runs a screen one point per item (so that each item fits a session), which leaves one
ranking per directory. This reads every finished, evaluated run under ``SCREEN`` (a ``seed_<k>`` directory
with ``run.json`` and ``eval/summary.json``), groups the runs by point (the directory above ``seed_<k>``), and
writes ``SCREEN/screen.md`` and ``SCREEN/screen.json``: per point the kernel, ``hdot`` and weight from the
run's lock, seeds, the eval task return (mean ± std over seeds, and relative to vanilla), the pooled actuation
coefficient relative to vanilla with its 95% bootstrap CI over runs (:func:`bfc.experiment.paper_metrics.
pooled_actuation`, as in the claim table), the barrier's eval return and share, mean velocity, violations, action
change and wall time.

The pick, fixed before the screen's shaped points were run: per kernel, the point with the highest mean eval
task return (``return_vanilla``) over at least 2 finished seeds. Return first because a shaping that costs the
task is no use whatever it saves; the actuation coefficient is shown beside it, not traded against it.

Run: ``python benchmarks/screen_table.py results/halfcheetah-screen`` (reads JSON only; no training).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from bfc.compiler.lock import read_lock
from bfc.errors import BfcError
from bfc.experiment.comparison import eval_energy_velocity
from bfc.experiment.paper_metrics import pooled_actuation
from bfc.experiment.runs import RunRecord, read_run
from bfc.experiment.statistics import as_float, bootstrap_rng
from bfc.store.atomic import atomic_write_text, write_json_atomic

REFERENCE = "vanilla"
MIN_SEEDS = 2


def find_runs(screen: Path) -> dict[str, list[RunRecord]]:
    """Every evaluated run under ``screen`` by point (its parent directory, relative to ``screen``)."""
    points: dict[str, list[RunRecord]] = {}
    for info in sorted(screen.rglob("seed_*/run.json")):
        root = info.parent
        seed = int(root.name.removeprefix("seed_"))
        record = read_run(root, root.parent.name, seed, evaluate=False)
        if record.evaluated:
            points.setdefault(root.parent.relative_to(screen).as_posix(), []).append(record)
    return points


def describe(record: RunRecord) -> dict[str, Any]:
    """Kernel, hdot and weight of a run (from its lock), or ``vanilla`` for a run trained without shaping."""
    if not record.info.get("shaping", False):
        return {"kernel": REFERENCE, "hdot": "", "weight": "", "a": "", "b": ""}
    barrier = read_lock(record.root / "lock.json").barriers[0]
    weight = f"auto ({barrier.weight:.3g})" if barrier.calibration is not None else barrier.weight
    params = barrier.params
    return {
        "kernel": barrier.kernel,
        "hdot": barrier.hdot,
        "weight": weight,
        "a": params.get("a"),
        "b": params.get("b", ""),
    }


def _mean(records: list[RunRecord], key: str) -> float:
    return float(np.mean([as_float((r.eval_summary or {}).get("mean", {}).get(key)) for r in records]))


def screen_rows(points: dict[str, list[RunRecord]]) -> list[dict[str, Any]]:
    """One row per point; ``relative_*`` against the point whose runs are vanilla."""
    kinds = {name: describe(runs[0]) for name, runs in points.items()}  # one lock read per point
    refs = [name for name, kind in kinds.items() if kind["kernel"] == REFERENCE]
    if len(refs) != 1:
        raise SystemExit(f"screen_table: expected one vanilla point, found {len(refs)}: {refs}")
    actuation = pooled_actuation({name: [eval_energy_velocity(r) for r in runs] for name, runs in points.items()},
                                 refs[0], bootstrap_rng)  # fmt: skip
    ref_return = _mean(points[refs[0]], "return_vanilla")
    rows = []
    for name, runs in points.items():
        returns = [as_float(r.eval_summary["mean"].get("return_vanilla")) for r in runs]
        relative = actuation[name]["relative"]
        rows.append({
            "point": name, **kinds[name], "seeds": sorted(r.seed for r in runs),
            "timesteps": sorted({int(r.info.get("timesteps_done") or 0) for r in runs}),
            "return_mean": float(np.mean(returns)),
            "return_std": float(np.std(returns, ddof=1)) if len(runs) > 1 else math.nan,
            "relative_return": float(np.mean(returns)) / ref_return if ref_return else math.nan,
            "relative_actuation": relative["mean"], "relative_actuation_ci": [relative["ci_low"], relative["ci_high"]],
            # Vanilla's eval scores it under the barrier of the spec it was given, which is no point's: left out.
            "return_barrier": math.nan if kinds[name]["kernel"] == REFERENCE else _mean(runs, "return_barrier"),
            # Σ |r_BF| / Σ |r_task| (what weight: auto targets); nan where an eval predates the field.
            "barrier_share": math.nan if kinds[name]["kernel"] == REFERENCE else _mean(runs, "barrier_share"),
            "mean_velocity": _mean(runs, "mean_velocity"),
            "violation_fraction": _mean(runs, "violation_fraction"),
            "action_change": _mean(runs, "action_change"),
            "wall_time_min": float(np.mean([as_float(r.info.get("wall_time_s")) for r in runs])) / 60,
        })  # fmt: skip
    return sorted(rows, key=lambda row: (row["kernel"] != REFERENCE, -row["return_mean"]))


def picks(rows: list[dict[str, Any]]) -> dict[str, str]:
    """Per shaped kernel, the point with the highest mean return over at least :data:`MIN_SEEDS` seeds."""
    best: dict[str, dict[str, Any]] = {}
    for row in rows:
        if row["kernel"] == REFERENCE or len(row["seeds"]) < MIN_SEEDS:
            continue
        if row["kernel"] not in best or row["return_mean"] > best[row["kernel"]]["return_mean"]:
            best[row["kernel"]] = row
    return {kernel: row["point"] for kernel, row in sorted(best.items())}


def _fmt(x: Any, digits: int = 3) -> str:
    if isinstance(x, float):
        return "–" if not math.isfinite(x) else f"{x:.{digits}g}"
    return str(x)


def markdown(screen: Path, rows: list[dict[str, Any]], chosen: dict[str, str]) -> str:
    lines = [f"# Screen: {screen.name}", "",
             "Every evaluated run under this directory (`python benchmarks/screen_table.py "
             f"{screen.as_posix()}`); eval = deterministic episodes of the final policy. Relative figures are "
             "against vanilla; the actuation coefficient is pooled (mean E / mean v²) with a 95% bootstrap CI "
             "over runs. Pick per kernel: the highest mean eval return over ≥ 2 seeds. Barrier return: Σ r_BF "
             "over an eval episode under the run's own barrier (none for vanilla), beside the task return; barrier "
             "share: Σ |r_BF| / Σ |r_task| over an eval episode (`weight: auto` sets it to its target under random "
             "actions; – for evals written before bfc recorded it).", "",
             "| point | kernel | a | b | hdot | weight | seeds | steps | return (mean ± std) | return / vanilla "
             "| barrier return | barrier share | act. coeff. / vanilla [95% CI] | velocity | violations "
             "| action change | min per run |",
             "|---|---|---:|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
    for r in rows:
        low, high = r["relative_actuation_ci"]
        mark = " **(pick)**" if r["point"] in chosen.values() else ""
        lines.append(
            f"| `{r['point']}`{mark} | {r['kernel']} | {_fmt(r['a'])} | {_fmt(r['b'])} | {r['hdot']} "
            f"| {_fmt(r['weight'])} "
            f"| {','.join(map(str, r['seeds']))} | {','.join(map(str, r['timesteps']))} "
            f"| {r['return_mean']:.0f} ± {_fmt(r['return_std'], 3)} | {_fmt(r['relative_return'])} "
            f"| {_fmt(r['return_barrier'])} | {_fmt(r['barrier_share'])} "
            f"| {_fmt(r['relative_actuation'])} [{_fmt(low)}, {_fmt(high)}] "
            f"| {_fmt(r['mean_velocity'])} "
            f"| {_fmt(r['violation_fraction'])} | {_fmt(r['action_change'])} | {r['wall_time_min']:.0f} |"
        )
    lines += ["", "Picks: " + (", ".join(f"{k}: `{v}`" for k, v in chosen.items()) or "none yet") + "."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("screen", type=Path, help="a screen directory, e.g. results/halfcheetah-screen")
    args = parser.parse_args(argv)
    try:
        points = find_runs(args.screen)
        if not points:
            raise SystemExit(f"screen_table: no evaluated run under {args.screen}")
        rows = screen_rows(points)
    except BfcError as e:
        print(e, file=sys.stderr)
        return 2
    chosen = picks(rows)
    text = markdown(args.screen, rows, chosen)
    atomic_write_text(args.screen / "screen.md", text)
    write_json_atomic(args.screen / "screen.json", {"rows": rows, "picks": chosen})
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
