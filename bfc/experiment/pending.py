"""The runs a ``bfc compare`` or ``bfc sweep`` command would still train (their ``--pending`` option).

A run is done when its run.json says ``finished`` (checked against its final policy, see
:meth:`bfc.store.rundir.RunDir.read_info`) with at least the requested steps: :meth:`bfc.store.rundir.RunDir.is_done`,
the rule ``bfc train --resume`` uses to return at once. So an empty answer means that rerunning the command only
rewrites its report, which is what ``results/queue.sh`` asks before it lets a deadline skip an item. Nothing is
written.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from bfc.errors import BfcError
from bfc.experiment.arms import check_arms
from bfc.experiment.compare import plan_runs
from bfc.experiment.jobs import run_budget
from bfc.experiment.sweep_grid import grid_points, param_items, point_name
from bfc.spec.load import load_spec
from bfc.store.rundir import RunDir

__all__ = ["compare_pending", "pending_lines", "run_left", "sweep_pending"]


def run_left(run_dir: Path, timesteps: int) -> str | None:
    """None when the run in ``run_dir`` is finished with at least ``timesteps`` steps, else what is left.

    The step a rerun starts from is that of the newest checkpoint, not run.json's ``timesteps_done``: on a machine
    that kept run.json but not the (uncommitted) checkpoints, a rerun trains from step 0.

    Returns:
        ``missing`` (no readable run.json), or e.g. ``running, resumes at 6144000 of 14745600 steps`` or
        ``running, 31600 steps done but no checkpoint, resumes at 0 of 150000 steps``.
    """
    run = RunDir(run_dir)
    try:
        info = run.read_info()
    except BfcError:
        return "missing"
    if RunDir.is_done(info, timesteps):
        return None
    status, done = info.get("status") or "no status", int(info.get("timesteps_done") or 0)
    latest = run.latest_checkpoint()
    if latest is None and done > 0:
        return f"{status}, {done} steps done but no checkpoint, resumes at 0 of {timesteps} steps"
    return f"{status}, resumes at {latest[0] if latest else 0} of {timesteps} steps"


def pending_lines(runs: Mapping[str, Path], timesteps: int) -> list[str]:
    """``"<key>: <what is left>"`` for every run of ``runs`` (key -> run directory) not yet done, in order."""
    lines = []
    for key, run_dir in runs.items():
        left = run_left(run_dir, timesteps)
        if left is not None:
            lines.append(f"{key}: {left}")
    return lines


def compare_pending(
    spec: str | Path,
    out: str | Path,
    seeds: Sequence[int],
    variants: Sequence[str],
    timesteps: int | None = None,
    arms: Mapping[str, Path] | None = None,
) -> list[str]:
    """The runs :func:`bfc.experiment.compare.compare` with these arguments would still train.

    Raises:
        BfcError: Bad spec, trainer section, variants or arms (as the command itself would).
    """
    loaded = load_spec(spec)
    budget = run_budget(loaded, timesteps)
    check_arms(loaded, arms or {}, variants)  # an arm's spec trains with the compared spec's budget
    runs = plan_runs(Path(out), list(variants), list(seeds))
    return pending_lines({r.key: r.out for r in runs}, budget)


def sweep_pending(
    spec: str | Path, out: str | Path, params: Sequence[str], seeds: Sequence[int], timesteps: int | None = None
) -> list[str]:
    """The runs :func:`bfc.experiment.sweep.sweep` with these arguments would still train.

    A point changes only the barrier, so every point has the spec's budget.

    Raises:
        BfcError: Bad spec, trainer section or ``--param`` (as the command itself would).
    """
    budget = run_budget(load_spec(spec), timesteps)
    names = [point_name(point) for point in grid_points(param_items(params))]
    points = Path(out) / "points"
    runs = {f"{name}/seed_{s}": points / name / f"seed_{s}" for s in seeds for name in names}  # sweep's order
    return pending_lines(runs, budget)
