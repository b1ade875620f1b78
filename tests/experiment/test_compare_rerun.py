"""Rerunning a finished ``bfc compare`` or ``bfc sweep`` leaves its runs' files as they were."""

from __future__ import annotations

from pathlib import Path

from bfc.experiment.compare import compare
from bfc.experiment.sweep import sweep

from ..train.test_train import CARTPOLE, spec_with_trainer
from .test_sweep import TINY_TRAINER


def _run_files(out: Path) -> dict[str, bytes]:
    """Every file of every run directory below ``out``, by path, but the liveness lock (never committed).

    ``.bfc-run.lock`` names the process that holds the run, so a resume that only checks it rewrites it.
    """
    files = sorted(out.rglob("seed_*/**/*"))
    return {str(p.relative_to(out)): p.read_bytes() for p in files if p.is_file() and p.name != ".bfc-run.lock"}


def test_rerunning_a_finished_compare_writes_nothing_into_its_runs(tmp_path: Path) -> None:
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    out = tmp_path / "cmp"
    assert compare(spec, out, seeds=[0], variants=["vanilla"], report=False) == {"vanilla/seed_0": 0}
    before = _run_files(out)
    assert "vanilla/seed_0/train.log" in before
    assert compare(spec, out, seeds=[0], variants=["vanilla"], report=False) == {"vanilla/seed_0": 0}
    assert _run_files(out) == before
    # A larger budget trains on, and that attempt is logged like any training.
    assert compare(spec, out, seeds=[0], variants=["vanilla"], timesteps=512, report=False) == {"vanilla/seed_0": 0}
    log = (out / "vanilla" / "seed_0" / "train.log").read_text(encoding="utf-8")
    assert log.count("--- ") == 2 and "--timesteps 512" in log


def test_rerunning_a_finished_sweep_writes_nothing_into_its_runs(tmp_path: Path) -> None:
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    out = tmp_path / "sweep"
    sweep(spec, out, ["delta.a=1"], seeds=[0], episodes=1)
    before = _run_files(out)
    assert any(name.endswith("seed_0/train.log") for name in before)
    sweep(spec, out, ["delta.a=1"], seeds=[0], episodes=1)
    assert _run_files(out) == before


def test_a_rerun_reports_finished_runs_first_in_plan_order(tmp_path: Path) -> None:
    """Finished runs are only checked, so their lines come first and in plan order: a committed log stays put."""
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    out = tmp_path / "cmp"
    compare(spec, out, seeds=[0, 2], variants=["vanilla"], jobs=2, report=False)
    lines: list[str] = []
    compare(spec, out, seeds=[0, 1, 2], variants=["vanilla"], jobs=2, report=False, progress=lines.append)
    assert lines == ["vanilla/seed_0: finished", "vanilla/seed_2: finished", "vanilla/seed_1: finished"]
    for _ in range(2):
        lines.clear()
        compare(spec, out, seeds=[0, 1, 2], variants=["vanilla"], jobs=2, report=False, progress=lines.append)
        assert lines == [f"vanilla/seed_{k}: finished" for k in range(3)]
