"""``bfc compare``: train every variant of a spec over a list of seeds, in parallel processes, then report.

Layout of the output directory (shared by ``bfc report``):

    <out>/compare.json            what was asked (spec, variants, seeds, budget, backend) and, as runs end,
                                  each run's exit code and attempts (``results``)
    <out>/<variant>/seed_<k>/     one run directory per variant and seed (see bfc.store.rundir)
    <out>/report.md, *.png        written by bfc.experiment.report

Each run is a separate ``bfc train ... --resume`` process, run by :mod:`bfc.experiment.executor` (local
subprocesses or Ray tasks), so a killed compare continues where every run left off, and a failed run is
reported instead of silently dropped.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bfc.errors import BfcError
from bfc.experiment.arms import check_arms
from bfc.experiment.executor import make_executor
from bfc.experiment.jobs import Job, run_budget, train_command
from bfc.experiment.labels import display_path
from bfc.experiment.selection import check_report_variants
from bfc.spec.load import load_spec
from bfc.store.atomic import write_json_atomic
from bfc.train.deadline import EXIT_DEADLINE
from bfc.train.variants import ALIASES, VARIANTS

__all__ = ["RunRequest", "compare", "parse_seeds", "plan_runs"]


def parse_seeds(text: str) -> list[int]:
    """``"0-4"`` -> ``[0, 1, 2, 3, 4]``; ``"1,3,7"`` -> ``[1, 3, 7]``; ``"0-2,9"`` -> ``[0, 1, 2, 9]``.

    Raises:
        BfcError: Not a list of non-negative integers or ranges.
    """
    seeds: list[int] = []
    try:
        for part in text.split(","):
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi < lo:
                    raise ValueError
                seeds += range(lo, hi + 1)
            else:
                seeds.append(int(part))
    except ValueError as e:
        raise BfcError(f"cannot read seeds {text!r}", field="--seeds", fix="write e.g. 0-4 or 0,1,2") from e
    if any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise BfcError(f"seeds {text!r} must be distinct and >= 0", field="--seeds", fix="write e.g. 0-4")
    return seeds


@dataclass(frozen=True)
class RunRequest:
    """One training run of a comparison."""

    variant: str
    seed: int
    out: Path
    spec: Path | None = None
    """The spec this run trains from, when not the compared one (an ``--arm``, :mod:`bfc.experiment.arms`)."""

    @property
    def key(self) -> str:
        """``<variant>/seed_<k>``: the run's label and its directory under the output directory."""
        return f"{self.variant}/seed_{self.seed}"

    def command(self, spec: Path, timesteps: int | None, stop_at: float | None = None) -> list[str]:
        """The ``bfc train`` command line of this run (``spec``: the compared one; ``stop_at``: its deadline)."""
        return train_command(self.spec or spec, self.out, self.seed, timesteps, variant=self.variant, stop_at=stop_at)


def plan_runs(
    out: Path, variants: list[str], seeds: list[int], arms: Mapping[str, Path] | None = None
) -> list[RunRequest]:
    """Every (variant, seed) pair, seeds interleaved so partial results cover every variant.

    ``arms``: the variants trained from their own spec (checked by :func:`bfc.experiment.arms.check_arms`).
    """
    names = [ALIASES.get(v, v) for v in variants]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        raise BfcError(f"unknown variants {unknown}", field="--variants", fix=f"use some of {', '.join(VARIANTS)}")
    arms = arms or {}
    return [RunRequest(v, s, out / v / f"seed_{s}", arms.get(v)) for s in seeds for v in names]


def compare(
    spec: str | Path,
    out: str | Path,
    seeds: list[int],
    variants: list[str],
    timesteps: int | None = None,
    jobs: int | None = None,
    retries: int = 1,
    report: bool = True,
    *,
    arms: Mapping[str, Path] | None = None,
    backend: str = "local",
    address: str | None = None,
    cpus_per_run: float | None = None,
    gpus_per_run: float | None = None,
    stop_at: float | None = None,
    progress: Callable[[str], None] | None = None,
    report_variants: list[str] | None = None,
) -> dict[str, int]:
    """Train all runs on a backend (a failed run is retried ``retries`` times, resuming), then report.

    Args:
        spec: The spec (its ``trainer:`` section says how to train).
        out: Output directory (see the module docstring); rerunning with the same arguments resumes.
        seeds: Training seeds of every variant.
        variants: Variant names (see :mod:`bfc.train.variants`).
        timesteps: Budget per run (default: the trainer section's).
        jobs: Local backend: runs trained at the same time (default 1).
        retries: Retries of a run whose training exits non-zero (it resumes from its checkpoint).
        report: Write report.md and the plots when the runs end.
        arms: Variants trained from their own spec, as written (``{"quadratic": Path("q.yaml")}``): each
            kernel at its own delta (:mod:`bfc.experiment.arms`).
        backend: ``local`` (subprocesses here) or ``ray`` (Ray tasks, :class:`bfc.experiment.ray_executor.RayExecutor`).
        address: Ray cluster address (default: a local Ray instance).
        cpus_per_run: Ray: CPUs per run (default 1).
        gpus_per_run: Ray: GPUs per run (default 0).
        stop_at: Epoch seconds by which every training checkpoints and stops (``bfc train --stop-at``). A run
            stopped so exits with :data:`bfc.train.deadline.EXIT_DEADLINE`, is not retried, and a rerun resumes
            it; while any run is stopped so, no report is written (it would show a part of the comparison).
        progress: Called with one line per finished or failed run (`bfc compare` prints them); None: silent.
        report_variants: Draw the report over these variants (aliases allowed) instead of the trained ones: a
            comparison grown in steps (one variant per command, so that two runs train side by side) reports
            against the reference runs an earlier compare left in ``out``. Recorded in compare.json, so a later
            ``bfc report`` redraws the same; the seeds are ``seeds``. Each name must be trained here or have runs
            in ``out`` already.

    Returns:
        Exit code of every run, by ``<variant>/seed_<k>`` (also written to compare.json's ``results``).

    Raises:
        BfcError: Bad spec, seeds, variants, arms or backend options, or no Ray cluster at ``address`` (before
            any run starts).
    """
    # Absolute for the children (a Ray worker runs elsewhere) but not through symlinks, so that a spec reached
    # through a link below the working directory is recorded relative to it.
    spec = Path(os.path.abspath(spec))
    base = load_spec(spec)  # fail fast on a bad spec, before any process starts
    arm_specs = check_arms(base, arms or {}, variants)
    executor = make_executor(backend, jobs=jobs, address=address, cpus_per_run=cpus_per_run,
                             gpus_per_run=gpus_per_run)  # fmt: skip
    out = Path(out)
    # Absolute run directories in the commands: a Ray worker does not run in this process's cwd.
    runs = plan_runs(out.resolve(), variants, seeds, arm_specs)
    if report_variants is not None:
        report_variants = check_report_variants(out, [r.variant for r in runs], report_variants)
    request: dict[str, Any] = {
        "spec": display_path(spec), "variants": sorted({r.variant for r in runs}, key=[r.variant for r in runs].index),
        "seeds": seeds, "timesteps": timesteps, "jobs": executor.describe().get("jobs"), "retries": retries,
        "backend": executor.backend, "executor": executor.describe(), "results": {},
    }  # fmt: skip
    if arm_specs:  # absent otherwise, so a compare.json of the compared spec alone reads as before
        request["arms"] = {k: display_path(v) for k, v in arm_specs.items()}
    if report_variants is not None:  # absent otherwise, as for arms
        request["report_variants"] = report_variants
    by_key = {r.key: r for r in runs}
    budget = run_budget(base, timesteps)  # every arm has the same: arms differ only in the shaping
    with executor:  # connects to Ray (or fails with a BfcError) before anything is written
        out.mkdir(parents=True, exist_ok=True)
        write_json_atomic(out / "compare.json", request)
        todo = [Job(r.key, r.command(spec, timesteps, stop_at), r.out, budget=budget) for r in runs]
        for result in executor.run(todo, retries):
            request["results"][result.key] = result.to_json()
            write_json_atomic(out / "compare.json", request)  # a report written meanwhile sees the exit codes
            where = by_key[result.key].out / "train.log"
            why = f" ({result.error})" if result.error else ""
            if progress is not None:
                state = "finished" if result.ok else f"FAILED (exit {result.exit_code}){why}, see {where}"
                if result.stopped_for_deadline:
                    state = "stopped for the deadline at its last checkpoint (a rerun resumes it)"
                progress(f"{result.key}: {state}")
    # Plan order, not completion order: a rerun that finds every run done then writes the same files.
    request["results"] = {r.key: request["results"][r.key] for r in runs if r.key in request["results"]}
    write_json_atomic(out / "compare.json", request)
    results = {key: entry["exit_code"] for key, entry in request["results"].items()}
    if report and EXIT_DEADLINE not in results.values():
        from bfc.experiment.report import write_report

        write_report(out)
    return results
