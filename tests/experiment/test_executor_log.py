"""What an attempt writes to the run's train.log: everything, except the quiet check of a run already done."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from bfc.experiment.jobs import Job
from bfc.experiment.local_executor import LocalExecutor, run_attempt


def _finished_run(run_dir: Path, steps: int) -> None:
    """A run directory whose run.json says finished after ``steps`` steps, with its final policy present."""
    (run_dir / "final").mkdir(parents=True)
    (run_dir / "final" / "model.zip").write_bytes(b"policy")
    info = {"status": "finished", "timesteps_done": steps, "final_model": "final/model.zip"}
    (run_dir / "run.json").write_text(json.dumps(info), encoding="utf-8")


def _job(run_dir: Path, code: int, budget: int | None) -> Job:
    """A job whose command prints a line and exits ``code`` (what `bfc train --resume` does on a done run)."""
    command = [sys.executable, "-c", f"print('checked the lock'); raise SystemExit({code})"]
    return Job("vanilla/seed_0", command, run_dir, budget=budget)


def test_a_done_run_is_checked_without_touching_its_log(tmp_path: Path) -> None:
    run_dir = tmp_path / "seed_0"
    _finished_run(run_dir, 1000)
    (run_dir / "train.log").write_text("the training's log\n", encoding="utf-8")
    assert run_attempt(_job(run_dir, 0, budget=1000), 1) == 0
    assert (run_dir / "train.log").read_text(encoding="utf-8") == "the training's log\n"


def test_a_failed_check_of_a_done_run_is_logged(tmp_path: Path) -> None:
    # A refused resume (the spec changed since the run) must say so in the log, as any failed attempt does.
    run_dir = tmp_path / "seed_0"
    _finished_run(run_dir, 1000)
    (run_dir / "train.log").write_text("the training's log\n", encoding="utf-8")
    with LocalExecutor(jobs=1) as executor:
        (result,) = executor.run([_job(run_dir, 2, budget=1000)])
    assert result.exit_code == 2
    log = (run_dir / "train.log").read_text(encoding="utf-8").splitlines()
    assert log[0] == "the training's log" and log[1].startswith("--- ") and " attempt 1: " in log[1]
    assert log[2] == "checked the lock"


@pytest.mark.parametrize(("steps", "budget"), [(1000, 2000), (1000, None), (None, 1000)])
def test_a_run_left_to_train_logs_every_attempt(tmp_path: Path, steps: int | None, budget: int | None) -> None:
    # More steps asked than done, no budget given, or no run yet: the attempt trains, and the log shows it live.
    run_dir = tmp_path / "seed_0"
    if steps is not None:
        _finished_run(run_dir, steps)
    assert run_attempt(_job(run_dir, 0, budget=budget), 1) == 0
    log = (run_dir / "train.log").read_text(encoding="utf-8").splitlines()
    assert log[0].startswith("--- ") and log[1] == "checked the lock"


def test_a_finished_run_whose_policy_is_gone_is_logged(tmp_path: Path) -> None:
    # run.json says finished but the final policy is missing: the resume trains again, so it is logged.
    run_dir = tmp_path / "seed_0"
    _finished_run(run_dir, 1000)
    (run_dir / "final" / "model.zip").unlink()
    assert run_attempt(_job(run_dir, 0, budget=1000), 1) == 0
    assert (run_dir / "train.log").read_text(encoding="utf-8").startswith("--- ")
