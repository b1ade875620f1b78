"""``--stop-at``: a training checkpoints and stops at its deadline, resumable; compare and sweep pass it on."""

from __future__ import annotations

import sys
import time
from datetime import UTC, datetime, timedelta
from pathlib import Path
from types import SimpleNamespace

import pytest
import torch
from typer.testing import CliRunner

from bfc.cli import app
from bfc.errors import BfcError
from bfc.experiment.compare import compare
from bfc.experiment.jobs import Job, train_command
from bfc.experiment.local_executor import LocalExecutor
from bfc.experiment.sweep import sweep
from bfc.store.rundir import RunDir
from bfc.train.deadline import EXIT_DEADLINE, NO_LIMIT, Deadline, DeadlineReached, format_stop_at, parse_stop_at
from bfc.train.run import train

from ..conftest import SPECS
from ..experiment.test_sweep import TINY_TRAINER
from .test_multi_gpu import TINY_RSL_RL, write_spec
from .test_train import CARTPOLE, spec_with_trainer

CARTPOLE_CONTINUOUS = (SPECS / "cartpole/continuous-exponential.yaml").read_text()

T0 = 1_800_000_000.0


class FlipClock:
    """``time.time`` for bfc.train.deadline: ``T0`` for the first ``calls`` reads, then a day later."""

    def __init__(self, calls: int) -> None:
        self.calls, self.reads = calls, 0

    def time(self) -> float:
        self.reads += 1
        return T0 if self.reads <= self.calls else T0 + 86_400


def deadline_after(monkeypatch: pytest.MonkeyPatch, reads: int) -> float:
    """A deadline an hour after ``T0`` that bfc.train.deadline sees pass after ``reads`` reads of its clock."""
    monkeypatch.setattr("bfc.train.deadline.time", SimpleNamespace(time=FlipClock(reads).time))
    return T0 + 3600


def test_stop_at_reads_iso_dates_and_times_and_refuses_a_bare_time():
    assert parse_stop_at("2026-12-18T18:58:00+00:00") == datetime(2026, 12, 18, 18, 58, tzinfo=UTC).timestamp()
    assert parse_stop_at("2026-12-18 18:58") == datetime(2026, 12, 18, 18, 58).timestamp()  # local time
    at = time.time() + 3600
    assert abs(parse_stop_at(format_stop_at(at)) - at) < 1  # what compare passes to its children reads back
    for bad in ("18:58", "2026-12-18", "tomorrow", ""):
        with pytest.raises(BfcError, match="ISO 8601") as e:
            parse_stop_at(bad)
        assert "--stop-at" in e.value.paragraph() and "2026-12-18T18:58" in e.value.paragraph()


def test_a_deadline_says_how_many_units_fit_before_its_margin():
    now = [100.0]
    deadline = Deadline(at=200.0, margin_s=40.0, clock=lambda: now[0])
    assert deadline.active and not deadline.reached()
    assert deadline.fits(None) == 1  # the first unit measures what one costs
    assert deadline.fits(20.0) == 3  # 60 s left before the margin
    now[0] = 160.0
    assert deadline.reached() and deadline.fits(1.0) == 0 and deadline.fits(None) == 0
    assert not Deadline().active and Deadline().fits(None) == NO_LIMIT and not Deadline().reached()


def stop_at_the_deadline(spec: Path, out: Path, monkeypatch: pytest.MonkeyPatch, reads: int) -> RunDir:
    """Train ``spec`` into ``out`` with a deadline that passes after ``reads`` clock reads; the run it left.

    Checks what every stop leaves: run.json ``interrupted`` at the step :class:`DeadlineReached` names, a
    checkpoint there, no final policy and no episode row after it. The clock is real again afterwards.
    """
    with pytest.raises(DeadlineReached) as e:
        train(spec, out=out, stop_at=deadline_after(monkeypatch, reads))
    monkeypatch.undo()
    run = RunDir(out)
    info = run.read_info()
    assert info["status"] == "interrupted" and info["timesteps_done"] == e.value.step
    assert run.latest_checkpoint()[0] == e.value.step and not (out / "final").exists()
    assert all(row["timesteps"] <= e.value.step for row in run.read_episodes())
    return run


def test_sb3_ppo_stops_between_two_rollouts_and_resumes_on_the_budget(tmp_path, monkeypatch):
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)  # 256 steps, rollouts of 64, checkpoints every 128
    # Reads: one before training, then one at each rollout's start: past the deadline at the second, step 64.
    run = stop_at_the_deadline(spec, tmp_path / "run", monkeypatch, reads=2)
    assert run.read_info()["timesteps_done"] == 64
    info = train(spec, out=run.root, resume=True).read_info()
    assert info["status"] == "finished" and info["timesteps_done"] == 256  # on the rollout grid: no overshoot


def test_sb3_td3_checkpoints_the_step_of_its_deadline_and_resumes_from_it(tmp_path, monkeypatch):
    trainer = {
        "algo": "sb3.td3",
        "timesteps": 200,
        "checkpoint_every": 100,
        "hyperparameters": {"learning_starts": 50, "batch_size": 16, "buffer_size": 1000},
        "policy_kwargs": {"net_arch": [8, 8]},
    }
    spec = spec_with_trainer(tmp_path, CARTPOLE_CONTINUOUS, trainer)
    # One read before training, then one a step: past the deadline at step 80, between two checkpoints.
    run = stop_at_the_deadline(spec, tmp_path / "run", monkeypatch, reads=80)
    assert run.read_info()["timesteps_done"] == 80 and (run.checkpoints / "ckpt_80_steps.buffer.pkl").is_file()
    info = train(spec, out=run.root, resume=True).read_info()
    assert info["status"] == "finished" and info["timesteps_done"] == 200


def test_rsl_rl_checkpoints_its_last_whole_iteration_at_the_deadline_and_resumes(tmp_path, monkeypatch):
    trainer = TINY_RSL_RL | {"timesteps": 512, "checkpoint_every": 256}  # 4 iterations, a checkpoint every 2
    spec = write_spec(tmp_path, trainer)
    # Reads: before training, before the first chunk (one iteration, to time it), then past the deadline.
    run = stop_at_the_deadline(spec, tmp_path / "run", monkeypatch, reads=2)
    assert run.read_info()["timesteps_done"] == 128
    assert torch.load(run.checkpoint_path(128, ".pt"), weights_only=True)["iterations_done"] == 1  # off the grid
    run = train(spec, out=run.root, resume=True)
    assert run.read_info()["status"] == "finished"
    assert torch.load(run.root / "final/model.pt", weights_only=True)["iterations_done"] == 4
    assert run.checkpoint_path(512, ".pt").is_file()


def test_a_deadline_that_does_not_come_changes_nothing_in_an_rsl_rl_training(tmp_path):
    """The deadline cuts learn() into other chunks (one iteration first, to time it); the training is the same."""
    spec = write_spec(tmp_path, TINY_RSL_RL | {"timesteps": 512, "checkpoint_every": 256})
    plain = train(spec, out=tmp_path / "plain", seed=3)
    timed = train(spec, out=tmp_path / "timed", seed=3, stop_at=time.time() + 86_400)
    a, b = (torch.load(run.root / "final/model.pt", weights_only=True)["actor_state_dict"] for run in (plain, timed))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_a_deadline_already_past_trains_nothing(tmp_path):
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    with pytest.raises(DeadlineReached) as e:
        train(spec, out=tmp_path / "run", stop_at=time.time() - 1)
    assert e.value.step == 0 and not (tmp_path / "run" / "run.json").exists()


def test_bfc_train_exits_3_at_its_deadline_and_2_on_a_bad_one(tmp_path):
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    past = (datetime.now().astimezone() - timedelta(minutes=1)).isoformat(timespec="seconds")
    result = CliRunner().invoke(app, ["train", str(spec), "--out", str(tmp_path / "run"), "--stop-at", past])
    assert result.exit_code == EXIT_DEADLINE and "rerun with --resume" in result.output
    result = CliRunner().invoke(app, ["train", str(spec), "--out", str(tmp_path / "run"), "--stop-at", "18:58"])
    assert result.exit_code == 2 and "--stop-at" in result.output and "Traceback" not in result.output


def test_a_job_stopped_for_its_deadline_is_not_retried(tmp_path):
    job = Job("vanilla/seed_0", [sys.executable, "-c", f"raise SystemExit({EXIT_DEADLINE})"], tmp_path / "run")
    with LocalExecutor() as executor:
        (result,) = list(executor.run([job], retries=2))
    assert result.stopped_for_deadline and result.attempts == 1


def test_compare_passes_the_deadline_on_and_writes_no_report_while_a_run_is_stopped(tmp_path):
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    assert train_command(spec, tmp_path, 0, None, stop_at=T0)[-2:] == ["--stop-at", format_stop_at(T0)]
    out = tmp_path / "cmp"
    codes = compare(spec, out, seeds=[0], variants=["vanilla", "exponential"], stop_at=time.time() - 1)
    assert codes == {"vanilla/seed_0": EXIT_DEADLINE, "exponential/seed_0": EXIT_DEADLINE}
    assert not (out / "report.md").exists()
    # The same compare without the deadline trains them (its report is bfc compare's as ever, tested elsewhere).
    assert compare(spec, out, seeds=[0], variants=["vanilla"], report=False) == {"vanilla/seed_0": 0}


def test_sweep_marks_points_stopped_for_the_deadline_and_writes_no_ranking(tmp_path):
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    out = tmp_path / "sweep"
    ranked = sweep(spec, out, ["delta.a=1"], seeds=[0], episodes=1, stop_at=time.time() - 1)
    assert [p["status"] for p in ranked] == ["stopped"] and not (out / "ranking.md").exists()
    assert "a rerun resumes it" in ranked[0]["runs"][0]["error"]
    ranked = sweep(spec, out, ["delta.a=1"], seeds=[0], episodes=1)
    assert [p["status"] for p in ranked] == ["finished"] and (out / "ranking.md").is_file()


def test_compare_cli_exits_3_when_runs_stopped_for_the_deadline(tmp_path):
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    past = (datetime.now().astimezone() - timedelta(minutes=1)).isoformat(timespec="seconds")
    args = ["compare", str(spec), "--seeds", "0", "--variants", "vanilla", "--out", str(tmp_path / "c")]
    result = CliRunner().invoke(app, [*args, "--stop-at", past])
    assert result.exit_code == EXIT_DEADLINE and "stopped for the deadline" in result.output
    assert "rerun the same command" in result.output
    assert Path(tmp_path / "c" / "compare.json").is_file()
