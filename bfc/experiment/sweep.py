"""``bfc sweep``: grid search over barrier parameters (the paper's search for delta), ranked by an eval metric.

Every point of the grid is the spec with some barrier fields set (``delta.a``, ``delta.b``, ``gamma``, ...);
each (point, seed) is trained as a separate ``bfc train ... --resume`` process, so a killed sweep continues
where every run left off. Finished runs are evaluated with deterministic episodes and the points are ranked
by one eval mean (default ``return_vanilla``: the task reward, which the shaping strength cannot inflate).

Layout of the output directory:

    <out>/sweep.json                       the request and every point's results (rewritten as runs finish)
    <out>/ranking.md                       the ranked table
    <out>/heatmap.png | sweep.png          metric over a 2-parameter grid | vs one parameter or by rank
    <out>/points/<name>/spec.yaml          the point's spec (name like ``delta.a=0.1,delta.b=5``)
    <out>/points/<name>/seed_<k>/          one run directory per seed (see bfc.store.rundir), with train.log
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bfc.errors import BfcError
from bfc.experiment.executor import make_executor
from bfc.experiment.jobs import Executor, Job, JobResult, run_budget, train_command
from bfc.experiment.labels import display_path
from bfc.experiment.sweep_grid import grid_points, param_items, point_name, point_spec
from bfc.experiment.sweep_report import plot_sweep, write_ranking
from bfc.spec.load import load_spec
from bfc.store.atomic import atomic_write_text, write_json_atomic
from bfc.store.rundir import RunDir

__all__ = ["DEFAULT_METRIC", "sweep"]

DEFAULT_METRIC = "return_vanilla"
"""Eval mean the points are ranked by when no metric is given."""

_EVAL_SEED = 10_000
"""Seed of the first eval episode (evaluate_run's default, away from training seeds)."""
_SUMMARY_FIELDS = ("return_vanilla", "return_shaped", "energy", "energy_abs", "actuation_coefficient",
                   "violation_fraction", "length")  # fmt: skip


def _job(point_dir: Path, seed: int, timesteps: int | None, key: str, budget: int, stop_at: float | None = None) -> Job:
    """The ``bfc train ... --resume`` job of one (point, seed): the point's spec.yaml into its ``seed_<k>``.

    ``budget``: the steps every run is asked for (``timesteps``, else the spec's; a point changes only the barrier).
    ``stop_at``: the trainings' deadline (epoch seconds).
    """
    out = point_dir / f"seed_{seed}"
    command = train_command(point_dir / "spec.yaml", out, seed, timesteps, stop_at=stop_at)
    return Job(key, command, out, budget=budget)


def _run_progress(run_dir: Path) -> tuple[str | None, int | None, int | None]:
    """``(status, timesteps_done, timesteps)`` from the run's run.json (all None when it has none)."""
    try:
        info = RunDir(run_dir).read_info()
    except BfcError:
        return None, None, None
    return info.get("status"), info.get("timesteps_done"), info.get("timesteps")


def _evaluate(run_dir: Path, episodes: int | None) -> dict[str, Any]:
    """``eval/summary.json`` of the run, reused when it evaluated the final model, else recomputed."""
    from bfc.evaluate.evaluate import evaluate_run

    run = RunDir(run_dir)
    if run.eval_summary.is_file() and run.final_policy() is not None and not run.eval_is_stale():
        try:
            summary = json.loads(run.eval_summary.read_text(encoding="utf-8"))
            same = summary.get("model") == "final/model.zip" and summary.get("seed") == _EVAL_SEED
            if same and episodes in {None, summary.get("episodes")}:
                return summary
        except (OSError, ValueError):
            pass
    return evaluate_run(run_dir, episodes=episodes, seed=_EVAL_SEED)


def _finite(value: Any) -> float | None:  # a JSON value
    return float(value) if isinstance(value, int | float) and math.isfinite(value) else None


def _stats(values: list[float | None]) -> dict[str, Any]:
    kept = np.asarray([v for v in values if v is not None], dtype=np.float64)
    if not kept.size:
        return {"mean": None, "std": None, "n": 0}
    # Sample std (ddof 1), as bfc compare's tables: the seeds are a sample of what the point would do.
    std = float(kept.std(ddof=1)) if kept.size > 1 else 0.0
    return {"mean": float(kept.mean()), "std": std, "n": int(kept.size)}


def _aggregate(point: dict[str, Any], metric: str) -> None:
    runs = point["runs"]
    done = [r for r in runs if r["status"] == "finished"]
    failed = [r for r in runs if r["status"] in {"failed", "eval_failed"}]
    point["n_finished"], point["n_failed"] = len(done), len(failed)
    point["metric"] = {"name": metric} | _stats([r["metric"] for r in done])
    point["metric"]["per_seed"] = {str(r["seed"]): r["metric"] for r in done}
    point["summary"] = {f: _stats([_finite(r["eval"]["mean"].get(f)) for r in done]) for f in _SUMMARY_FIELDS}
    if any(r["status"] == "stopped" for r in runs):
        point["status"] = "stopped"  # for a deadline: a rerun resumes it
    elif len(done) + len(failed) < len(runs):
        point["status"] = "running" if done or failed else "pending"
    else:
        point["status"] = "failed" if not done else ("partial" if failed else "finished")


def _rank(points: list[dict[str, Any]], minimize: bool) -> list[dict[str, Any]]:
    valued = [p for p in points if p["metric"]["mean"] is not None]
    valued.sort(key=lambda p: p["metric"]["mean"] if minimize else -p["metric"]["mean"])  # stable: grid order
    for rank, point in enumerate(valued, start=1):
        point["rank"] = rank
    rest = [p for p in points if p["metric"]["mean"] is None]
    for point in rest:
        point["rank"] = None
    return valued + rest


def _check_metric(metric: str) -> None:
    from bfc.metrics.episode import EPISODE_FIELDS

    if metric not in EPISODE_FIELDS and not metric.startswith("return_barrier/"):
        raise BfcError(
            f"unknown metric {metric!r}",
            field="--metric",
            fix=f"use an eval mean: {', '.join(EPISODE_FIELDS)} or return_barrier/<term>",
        )


def sweep(
    spec: str | Path,
    out: str | Path,
    params: Mapping[str, Sequence[float]] | Sequence[tuple[str, Sequence[float]] | str],
    seeds: Sequence[int],
    timesteps: int | None = None,
    jobs: int | None = None,
    metric: str | None = None,
    retries: int = 0,
    *,
    minimize: bool = False,
    episodes: int | None = None,
    backend: str = "local",
    address: str | None = None,
    cpus_per_run: float | None = None,
    gpus_per_run: float | None = None,
    executor: Executor | None = None,
    stop_at: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """Train every (grid point, seed) on a backend, evaluate, rank, and write the report.

    Args:
        spec: The spec swept over (its ``trainer:`` section says how to train).
        out: Output directory (see the module docstring); rerunning with the same arguments resumes.
        params: ``(key, values)`` pairs from :func:`parse_param` (or a mapping, or ``KEY=V1,...`` strings).
        seeds: Training seeds of every point.
        timesteps: Budget per run (default: the trainer section's).
        jobs: Local backend: runs trained at the same time (default 1).
        metric: Eval mean to rank by (default :data:`DEFAULT_METRIC`, the task reward).
        retries: Retries of a failed run (it resumes from its checkpoint).
        minimize: Lower metric is better (energy, actuation coefficient, violations, ...).
        episodes: Deterministic eval episodes per run (default: the trainer section's ``eval_episodes``).
        backend: ``local`` (subprocesses here) or ``ray`` (see :class:`bfc.experiment.ray_executor.RayExecutor`).
        address: Ray cluster address (default: a local Ray instance).
        cpus_per_run: Ray: CPUs per run (default 1).
        gpus_per_run: Ray: GPUs per run (default 0).
        executor: Runs the trainings instead of the one ``backend`` and its options describe (tests, embedding).
        stop_at: Epoch seconds by which every training checkpoints and stops (``bfc train --stop-at``): such a
            run is ``stopped`` in sweep.json, a rerun resumes it, and while any run is stopped so the ranking and
            the heat map are not written.
        progress: Called with one line per run as it ends (`bfc sweep` prints them); None: silent.

    Returns:
        One dict per point, best first; points with no finished, evaluated run come last with ``rank: None``.

    Raises:
        BfcError: Bad spec, trainer section, parameter, point value, seeds, metric or backend options, or no Ray
            cluster at ``address`` (before anything trains).
    """
    loaded = load_spec(spec)
    budget = run_budget(loaded, timesteps)
    metric = metric or DEFAULT_METRIC
    _check_metric(metric)
    seeds = [int(s) for s in seeds]
    if not seeds or any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise BfcError(f"seeds {seeds} must be distinct, >= 0 and at least one", field="--seeds", fix="e.g. 0-4")
    items = param_items(params)
    if not items:
        raise BfcError("nothing to sweep", field="--param", fix="give at least one --param, e.g. delta.a=0.1,1")
    grid = grid_points(items)
    specs = [point_spec(loaded, point) for point in grid]  # every point is validated before any run starts
    names = [point_name(point) for point in grid]
    if len(set(names)) != len(names):
        raise BfcError("two grid points have the same name", field="--param", fix="give values that differ visibly")
    if executor is None:
        executor = make_executor(backend, jobs=jobs, address=address, cpus_per_run=cpus_per_run,
                                 gpus_per_run=gpus_per_run)  # fmt: skip
    with executor:  # connects to Ray (or fails with a BfcError) before anything is written
        out = Path(out).resolve()
        points: list[dict[str, Any]] = []
        for point, name, point_loaded in zip(grid, names, specs, strict=True):
            spec_path = out / "points" / name / "spec.yaml"
            atomic_write_text(spec_path, point_loaded.text)
            runs = [{"seed": s, "dir": f"points/{name}/seed_{s}", "status": "pending", "exit_code": None,
                     "attempts": None, "timesteps_done": None, "timesteps": None, "error": None, "metric": None,
                     "eval": None} for s in seeds]  # fmt: skip
            points.append({"name": name, "values": point, "spec": f"points/{name}/spec.yaml", "runs": runs})
        request = {
            "spec": display_path(os.path.abspath(spec)),  # as typed relative to the cwd, not a resolved link
            "params": {key: values for key, values in items},
            "seeds": seeds,
            "timesteps": timesteps,
            "jobs": executor.describe().get("jobs"),
            "retries": retries,
            "backend": executor.backend,
            "executor": executor.describe(),
            "metric": metric,
            "minimize": minimize,
            "episodes": episodes,
        }

        def save() -> list[dict[str, Any]]:
            for point in points:
                _aggregate(point, metric)
            ranked = _rank(points, minimize)
            ranking = [p["name"] for p in ranked if p["rank"]]
            write_json_atomic(out / "sweep.json", {"request": request, "ranking": ranking, "points": points})
            return ranked

        save()
        # Seeds outer, so partial results cover every point.
        plan = {f"{names[i]}/seed_{s}": (i, s) for s in seeds for i in range(len(grid))}
        todo = [_job(out / "points" / names[i], s, timesteps, key, budget, stop_at) for key, (i, s) in plan.items()]
        for result in executor.run(todo, retries):
            i, seed = plan[result.key]
            record = next(r for r in points[i]["runs"] if r["seed"] == seed)
            line = _record(record, result, out / record["dir"], episodes, metric)
            if progress is not None:
                progress(line)
            save()
    ranked = save()
    if not any(point["status"] == "stopped" for point in points):  # save() aggregated each point's runs
        write_ranking(out, ranked, request)
        plot_sweep(out, ranked, request)
    return ranked


def _record(record: dict[str, Any], result: JobResult, run_dir: Path, episodes: int | None, metric: str) -> str:
    """Fill a run's sweep.json record from how its training ended (and its evaluation, when it finished).

    Returns:
        One line saying how the run ended.
    """
    label = f"{run_dir.parent.name}/{run_dir.name}"
    status, record["timesteps_done"], record["timesteps"] = _run_progress(run_dir)
    record["exit_code"], record["attempts"] = result.exit_code, result.attempts
    if result.stopped_for_deadline:
        done = record["timesteps_done"] or 0
        record["status"], record["error"] = "stopped", f"stopped for the deadline at {done} steps; a rerun resumes it"
        return f"{label}: stopped for the deadline at {done} steps (a rerun resumes it)"
    if result.exit_code != 0 or status != "finished":
        # A zero exit without a finished run.json counts too: the ranking must not take an unfinished policy.
        why = f"exited {result.exit_code}" + (f" ({result.error})" if result.error else "")
        why += "" if status == "finished" else f", run.json status {status or 'missing'}"
        record["status"], record["error"] = "failed", f"training {why}; see {record['dir']}/train.log"
        return f"{label}: FAILED ({why}), see {run_dir}/train.log"
    try:
        summary = _evaluate(run_dir, episodes)
    except Exception as e:  # a finished run that cannot be evaluated is a failure, not a crash
        record["status"], record["error"] = "eval_failed", f"evaluation failed: {e}"
        return f"{label}: trained, but evaluation FAILED ({e})"
    else:
        record["status"], record["error"] = "finished", None
        record["eval"] = {"episodes": summary["episodes"], "mean": summary["mean"], "std": summary["std"]}
        record["metric"] = _finite(summary["mean"].get(metric))
        return f"{label}: finished, {metric} = {record['metric']}"
