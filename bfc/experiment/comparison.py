"""The numbers of a comparison: runs of a ``bfc compare`` directory, learning curves, bootstrap statistics.

Reads the layout of :mod:`bfc.experiment.compare` (``DIR/compare.json``, ``DIR/<variant>/seed_<k>/`` run
directories with ``run.json``, ``episodes.jsonl`` and ``eval/summary.json``) and writes, each atomically:

    DIR/report.md             the command, budget, seeds, run status, the table, the plots, the versions
    DIR/summary.json          every number of the table (and the curves), for tests and later tools
    DIR/curve_velocity.png    learning curve of the curve metric (velocity; vanilla return without one)
    DIR/energy_vs_velocity.png  one point per run (energy_to_stabilise.png for envs without a velocity)
    DIR/terms.png             training vanilla and barrier returns, and the barrier's share
    DIR/violations.png        training bound-violation fraction

Statistics are over seeds, vanilla being the reference. Only *finished* runs enter them (eval columns:
finished and evaluated); every other seed is marked in the report with the reason, never dropped silently.

- Relative actuation coefficient: ``mean_s AC(variant, s) / mean_s AC(vanilla, s)``, ``AC`` the run's mean
  over its deterministic eval episodes of ``E / v^2``. Envs without a velocity (CartPole) use the energy
  to stabilise instead: per run, the mean over its stabilised initial angles of ``sum |F dx|``.
- Relative time: learning curve per run = the curve metric of training episodes, averaged per bin of
  :data:`N_BINS` equal bins over ``[0, budget]``, forward-filled. Target = the best bin of vanilla's
  mean curve; a run's time = the first bin end where its own curve reaches the target; relative time
  = mean over the variant's seeds that reached it / the same over vanilla's.
- 95% CIs: percentile bootstrap over seeds (variant and vanilla resampled independently),
  :data:`N_BOOT` resamples from a Generator seeded by :data:`BOOT_SEED` and the statistic's name, so a
  report is reproducible and adding a variant leaves the others' intervals unchanged.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from bfc.experiment import paper_metrics
from bfc.experiment.labels import compare_command_line, display_path
from bfc.experiment.runs import RunRecord, budget_of, collect_runs, read_compare
from bfc.experiment.selection import listed_report_variants, select
from bfc.experiment.statistics import (
    BOOT_SEED,
    CI,
    N_BINS,
    N_BOOT,
    as_float,
    bin_ends,
    bootstrap_mean,
    bootstrap_ratio,
    bootstrap_rng,
    finite_values,
    run_curve,
    stabilise_energy,
)

__all__ = ["CURVE_FIELDS", "EVAL_FIELDS", "PLOTS", "REFERENCE", "build_summary", "eval_energy_velocity", "summary_json"]

REFERENCE = "vanilla"
"""The variant every relative number is relative to (the first variant when it is absent)."""
EVAL_FIELDS = (
    "mean_velocity",
    "energy",
    "energy_abs",
    "actuation_coefficient",
    "return_vanilla",
    "return_barrier",
    "barrier_share",
    "action_change",
    "violation_fraction",
)
"""Eval-summary fields reported per variant (mean over seeds of each run's mean over eval episodes)."""
CURVE_FIELDS = ("return_vanilla", "return_barrier", "barrier_share", "violation_fraction")
"""Training-episode fields binned into curves, besides the curve metric."""
PLOTS = ("curve_velocity.png", "terms.png", "violations.png")
"""Plots written for every env (plus energy_vs_velocity.png or energy_to_stabilise.png)."""


def _has_velocity(records: list[RunRecord]) -> bool:
    """Whether any episode (training or eval) has a finite mean velocity."""
    for r in records:
        if any(math.isfinite(as_float(row.get("mean_velocity"))) for row in r.episodes):
            return True
        if r.eval_summary and math.isfinite(as_float(r.eval_summary.get("mean", {}).get("mean_velocity"))):
            return True
    return False


def _every_curve_has_velocity(records: list[RunRecord], source: str) -> bool:
    """Whether every run's curve rows (its periodic evals, or its training episodes) report a mean velocity.

    Runs logged by an older bfc may lack it; the curves then follow the vanilla return, which every row has,
    rather than compare runs with a velocity curve against runs without one.
    """

    def has(rows: list[dict[str, Any]]) -> bool:
        return any(math.isfinite(as_float(row.get("mean_velocity"))) for row in rows)

    return bool(records) and all(has(r.evals if source == "periodic evaluations" else r.episodes) for r in records)


def _interval(point: Any, low: Any, high: Any, **extra: Any) -> dict[str, Any]:
    return {"mean": float(point), "ci_low": float(low), "ci_high": float(high)} | extra


def _eval_value(record: RunRecord, name: str) -> float:
    """One per-run eval number (``energy_to_stabilise`` or a field of the eval summary's ``mean``)."""
    assert record.eval_summary is not None
    if name == "energy_to_stabilise":
        return stabilise_energy(record.eval_summary.get("stabilise"))
    if name == "energy_abs_per_step":
        # Episodes that end early (falls) spend less energy in all; per step, runs of any length compare.
        rows = record.eval_summary.get("per_episode") or []
        values = [as_float(r.get("energy_abs")) / r["length"] for r in rows if r.get("length")]
        values = [v for v in values if math.isfinite(v)]
        return float(np.mean(values)) if values else math.nan
    return as_float(record.eval_summary.get("mean", {}).get(name))


def _eval_stats(records: list[RunRecord], name: str, label: str) -> dict[str, Any]:
    """Mean, std, CI and per-seed values of one eval number over a variant's evaluated seeds."""
    per_seed = {str(r.seed): _eval_value(r, name) for r in records if r.evaluated}
    values = finite_values(list(per_seed.values()))
    mean, low, high = bootstrap_mean(values, bootstrap_rng(label))
    std = float(values.std(ddof=1)) if values.size > 1 else (0.0 if values.size else math.nan)
    return _interval(mean, low, high, std=std, n=int(values.size), per_seed=per_seed)


def _curve_stats(curves: np.ndarray, label: str) -> dict[str, Any]:
    """Mean curve over seeds with its per-bin CI. ``curves``: shape ``[S, B]``."""
    mean, low, high = bootstrap_mean(curves, bootstrap_rng(label))
    n = np.isfinite(curves).sum(axis=0) if len(curves) else np.zeros(N_BINS, dtype=int)
    return {"mean": mean.tolist(), "ci_low": low.tolist(), "ci_high": high.tolist(), "n": n.tolist()}


def _training_curves(finished: dict[str, list[RunRecord]], metric: str, budget: int) -> dict[str, Any]:
    """Mean training curve and CI per variant of one episode field, over the finished seeds."""
    out = {}
    for v, rs in finished.items():
        per_run = np.array([run_curve(r, metric, budget) for r in rs]).reshape(len(rs), N_BINS)
        out[v] = _curve_stats(per_run, f"curve/{metric}/{v}")
    return out


def _stabilise_curves(records: list[RunRecord], label: str) -> dict[str, Any]:
    """Energy to stabilise vs initial angle over a variant's evaluated seeds (stabilised starts only)."""
    runs = [r.eval_summary["stabilise"] for r in records if r.evaluated and r.eval_summary.get("stabilise")]
    angles = sorted({round(float(a), 6) for s in runs for a in s.get("angles", [])})
    grid = np.full((len(runs), len(angles)), np.nan)
    for i, s in enumerate(runs):
        for a, e, ok in zip(s.get("angles", []), s.get("energy_abs", []), s.get("stabilised", []), strict=False):
            if ok:
                grid[i, angles.index(round(float(a), 6))] = as_float(e)
    mean, low, high = bootstrap_mean(grid, bootstrap_rng(label)) if angles else (np.array([]),) * 3
    stabilised = np.isfinite(grid).sum(axis=0).tolist() if angles else []
    return {"angles": angles, "mean": np.atleast_1d(mean).tolist(), "ci_low": np.atleast_1d(low).tolist(),
            "ci_high": np.atleast_1d(high).tolist(), "stabilised": stabilised, "runs": len(runs)}  # fmt: skip


def _run_entry(record: RunRecord, time_to_target: dict[str, float]) -> dict[str, Any]:
    return {
        "state": record.state,
        "detail": record.detail,
        "timesteps_done": int(record.info.get("timesteps_done") or 0),
        "timesteps": int(record.info.get("timesteps") or 0),
        "wall_time_s": as_float(record.info.get("wall_time_s")),
        "evaluated": record.evaluated,
        "eval_note": record.eval_note,
        "exit_code": record.exit_code,
        "attempts": record.attempts,
        "time_to_target": time_to_target,
        "periodic_evals": len({row.get("timesteps") for row in record.evals}),
    }


def _first(records: list[RunRecord], key: str) -> Any:
    return next((r.info[key] for r in records if r.info.get(key)), None)


def _eval_rows(record: RunRecord) -> list[dict[str, Any]]:
    return (record.eval_summary or {}).get("per_episode") or []


def eval_energy_velocity(record: RunRecord) -> tuple[np.ndarray, np.ndarray]:
    """A run's eval episodes as ``(energy E [K], mean velocity [K])``, the input of the pooled actuation coefficient."""
    rows = _eval_rows(record)
    return (np.asarray([as_float(e.get("energy")) for e in rows]),
            np.asarray([as_float(e.get("mean_velocity")) for e in rows]))  # fmt: skip


def _velocity_energy_points(record: RunRecord, source: str) -> tuple[np.ndarray, np.ndarray]:
    rows = record.evals if source == "periodic evaluations" else record.episodes
    v = np.asarray([as_float(r.get("mean_velocity")) for r in rows], dtype=np.float64)
    e = np.asarray([as_float(r.get("energy")) for r in rows], dtype=np.float64)
    return v, e


def _paper_section(
    by_variant: dict[str, list[RunRecord]], finished: dict[str, list[RunRecord]], reference: str, mode: str
) -> dict[str, Any]:
    """The :mod:`bfc.experiment.paper_metrics` numbers of the env's mode (see the module docstring)."""
    evaluated = {v: [r for r in rs if r.evaluated] for v, rs in by_variant.items()}
    if mode == "stabilise":
        runs = {v: [r.eval_summary["stabilise"] for r in rs if r.eval_summary.get("stabilise")]
                for v, rs in evaluated.items()}  # fmt: skip
        return {"stabilised_starts": paper_metrics.stabilised_starts(runs, reference, bootstrap_rng)}
    if mode == "energy":
        tracking = {v: [r.eval_summary["tracking"] for r in rs if r.eval_summary.get("tracking")]
                    for v, rs in evaluated.items()}  # fmt: skip
        if not any(tracking.values()):
            return {}
        return {"matched_tracking": paper_metrics.matched_tracking(tracking, reference, bootstrap_rng)}
    if mode != "velocity":
        return {}
    episodes = {v: [eval_energy_velocity(r) for r in rs] for v, rs in evaluated.items()}
    runs = [r for rs in finished.values() for r in rs]
    source = "periodic evaluations" if runs and all(r.evals for r in runs) else "training episodes"
    points = {v: [_velocity_energy_points(r, source) for r in rs] for v, rs in finished.items()}
    pooled = paper_metrics.pooled_actuation(episodes, reference, bootstrap_rng)
    for v, rs in evaluated.items():  # name each run's own coefficient by its seed, for the per-seed table
        pooled[v]["per_seed"] = {str(r.seed): value for r, value in zip(rs, pooled[v].pop("per_run"), strict=True)}
    return {
        "pooled_actuation": pooled,
        "matched_velocity": paper_metrics.matched_velocity(points, reference, bootstrap_rng, source),
    }


def _headline(
    paper: dict[str, Any],
    mode: str,
    variant: str,
    relative_key: str,
    point: float,
    low: float,
    high: float,
    own: list[float],
    ref: list[float],
) -> dict[str, Any]:
    """The relative energy number a report leads with, and what it is."""
    if mode == "velocity":
        rel = paper["pooled_actuation"][variant]["relative"]
        return rel | {"what": "pooled actuation coefficient mean E / mean v^2, variant / reference"}
    if mode == "stabilise":
        entry = paper["stabilised_starts"][variant]
        what = (f"energy to stabilise over the {len(entry['common_angles'])} start(s) every run of both variants "
                "stabilised, variant / reference")  # fmt: skip
        return entry["relative_energy"] | {"what": what, "common_starts": len(entry["common_angles"])}
    if "matched_tracking" in paper:
        rel = paper["matched_tracking"]["variants"][variant]["relative"]
        what = ("energy per step sum |dq tau| at matched tracking: fixed commands, the runs that track each, "
                "mean over commands of variant / reference")  # fmt: skip
        return rel | {"what": what}
    return _interval(point, low, high, n=len(finite_values(own)), reference_n=len(finite_values(ref))) | {
        "what": "eval energy per step sum |dq tau| / length, variant / reference"
    }


def build_summary(
    out_dir: Path, evaluate: bool = True, variants: list[str] | None = None, seeds: list[int] | None = None
) -> dict[str, Any]:
    """Every number of the report (JSON-ready once NaN is mapped to null).

    Args:
        out_dir: The compare directory.
        evaluate: Evaluate finished runs that have no evaluation yet.
        variants: Report these variants instead of the ones compare.json lists (:mod:`bfc.experiment.selection`).
            None: its ``report_variants`` if a ``bfc compare --report-variants`` recorded them, else the listed.
        seeds: Report these seeds instead of the ones compare.json lists.

    Raises:
        BfcError: Not a compare directory, or a selected variant with no runs in it.
    """
    listed = read_compare(out_dir)
    field = "--variants"
    if variants is None:  # a `bfc compare --report-variants` is redrawn over the same variants
        variants = listed_report_variants(listed, out_dir / "compare.json")
        field = "report_variants"
    compare = select(listed, out_dir, variants, seeds, variants_field=field)
    records = collect_runs(out_dir, compare, evaluate)
    if "selection" in compare:
        compare["selection"]["spec_files"] = _unlisted_spec_files(records, listed)
        compare["selection"]["recorded"] = field == "report_variants" and seeds is None
    variants = list(compare["variants"])
    reference = REFERENCE if REFERENCE in variants else variants[0]
    budget = budget_of(compare, records)
    velocity = _has_velocity(records)
    by_variant = {v: [r for r in records if r.variant == v] for v in variants}
    finished = {v: [r for r in rs if r.finished] for v, rs in by_variant.items()}
    every_finished = [r for rs in finished.values() for r in rs]
    curve_source = (
        "periodic evaluations" if every_finished and all(r.evals for r in every_finished) else "training episodes"
    )
    metric = "mean_velocity" if _every_curve_has_velocity(every_finished, curve_source) else "return_vanilla"

    curves = {name: _training_curves(finished, name, budget) for name in dict.fromkeys((metric, *CURVE_FIELDS))}
    ends = bin_ends(budget)
    run_curves = {
        v: {str(r.seed): run_curve(r, metric, budget, curve_source) for r in rs} for v, rs in finished.items()
    }
    thresholds = paper_metrics.threshold_times(run_curves, ends, reference, bootstrap_rng)
    if curve_source == "periodic evaluations":
        curves["eval/" + metric] = {
            v: _curve_stats(np.array(list(c.values())).reshape(len(c), N_BINS), f"curve/eval/{metric}/{v}")
            for v, c in run_curves.items()
        }

    # What the relative energy column compares: the actuation coefficient E / v^2 (walkers), the energy to
    # stabilise (CartPole), or, for envs with neither (Go1 tracking tasks), the eval energy sum |dq * tau|.
    has_stabilise = any(r.evaluated and r.eval_summary.get("stabilise") for r in records)
    mode = "velocity" if velocity else "stabilise" if has_stabilise else "energy"
    energy_name = {
        "velocity": "actuation_coefficient",
        "stabilise": "energy_to_stabilise",
        "energy": "energy_abs_per_step",
    }[mode]
    relative_key = {
        "velocity": "relative_actuation_coefficient",
        "stabilise": "relative_energy_to_stabilise",
        "energy": "relative_energy_per_step",
    }[mode]
    extra_fields = {"velocity": (), "stabilise": ("energy_to_stabilise",), "energy": ("energy_abs_per_step", "length")}
    eval_names = (*EVAL_FIELDS, *extra_fields[mode])
    stats = {v: {name: _eval_stats(by_variant[v], name, f"eval/{name}/{v}") for name in eval_names} for v in variants}
    ref = list(stats[reference][energy_name]["per_seed"].values())
    paper = _paper_section(by_variant, finished, reference, mode)
    table: dict[str, Any] = {}
    for v in variants:
        own = list(stats[v][energy_name]["per_seed"].values())
        point, low, high = bootstrap_ratio(np.asarray(own), np.asarray(ref), bootstrap_rng(f"{relative_key}/{v}"))
        table[v] = {
            "seeds_finished": [r.seed for r in finished[v]],
            "seeds_evaluated": [r.seed for r in by_variant[v] if r.evaluated],
            relative_key: _interval(point, low, high, n=len(finite_values(own)), reference_n=len(finite_values(ref))),
            "headline": _headline(paper, mode, v, relative_key, point, low, high, own, ref),
            "time_to_target": {f: thresholds[f]["variants"][v] for f in thresholds},
            "eval": stats[v],
        }
    return {
        "dir": display_path(out_dir),
        "spec": display_path(compare["spec"]) if compare.get("spec") else compare.get("spec"),
        "env_id": _first(records, "env_id"),
        "algo": (_first(records, "trainer") or {}).get("algo"),
        "versions": _first(records, "versions") or {},
        "compare": compare,
        "command": compare_command_line(listed, out_dir),
        "budget": budget,
        "seeds": [int(s) for s in compare["seeds"]],
        "variants": variants,
        "reference": reference,
        "has_velocity": velocity,
        "mode": mode,
        "curve_metric": metric,
        "energy_metric": energy_name,
        "relative_key": relative_key,
        "curve_source": curve_source,
        "targets": {f: thresholds[f]["target"] for f in thresholds},
        "bin_ends": ends.tolist(),
        "bootstrap": {"resamples": N_BOOT, "seed": BOOT_SEED, "ci": CI},
        "runs": {
            v: {
                str(r.seed): _run_entry(
                    r,
                    {
                        f: thresholds[f]["variants"].get(v, {}).get("per_seed", {}).get(str(r.seed), math.nan)
                        for f in thresholds
                    },  # fmt: skip
                )
                for r in by_variant[v]
            }
            for v in variants
        },
        "paper": paper,
        "table": table,
        "curves": curves,
        "stabilise": {v: _stabilise_curves(by_variant[v], f"stabilise/{v}") for v in variants}
        if mode == "stabilise"
        else {},
    }


def _unlisted_spec_files(records: list[RunRecord], listed: dict[str, Any]) -> dict[str, str]:
    """File name of the spec each selected variant that the last compare did not list trained from (run.json)."""
    names: dict[str, str] = {}
    for r in records:
        spec_file = r.info.get("spec_file")
        if r.variant not in listed["variants"] and r.variant not in names and isinstance(spec_file, str):
            names[r.variant] = Path(spec_file).name
    return names


def _jsonable(obj: Any) -> Any:  # a JSON-like tree
    """NaN/inf -> None, numpy scalars -> Python, recursively."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def summary_json(summary: dict[str, Any]) -> str:
    """The text of ``summary.json``: strict JSON (NaN -> null), indented."""
    return json.dumps(_jsonable(summary), indent=2, allow_nan=False) + "\n"
