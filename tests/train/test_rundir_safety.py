"""Run directories never lose or mix data: one writer, runs only, durable files, verified checkpoints, disk full."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bfc.cli import app
from bfc.errors import BfcError
from bfc.evaluate.evaluate import evaluate_run
from bfc.experiment.jobs import PID_FILE
from bfc.experiment.runs import read_run
from bfc.store.atomic import durable_save
from bfc.store.rundir import EXECUTOR_FILES, LOCK_NAME, RunDir
from bfc.train.run import train

from ..experiment.test_sweep import TINY_TRAINER
from .test_train import CARTPOLE, spec_with_trainer

LONG = TINY_TRAINER | {"timesteps": 1_000_000}
"""Trains until killed (a few hundred steps a second)."""


def _wait_for(predicate, timeout: float = 60.0, what: str = "") -> None:
    deadline = time.time() + timeout
    while not predicate():
        if time.time() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _running(run: RunDir) -> bool:
    try:
        return run.exists() and run.read_info().get("status") == "running"
    except BfcError:
        return False


def _stop(proc: subprocess.Popen) -> None:
    """End a process this test started (its own session: it and its children)."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One tiny finished SB3 run (checkpoints at 128 and 256 steps), copied by the tests that change it."""
    root = tmp_path_factory.mktemp("finished")
    spec = spec_with_trainer(root, CARTPOLE, TINY_TRAINER)
    train(spec, out=root / "run")
    return root


def _copy_run(finished_run: Path, tmp_path: Path) -> tuple[Path, RunDir]:
    shutil.copytree(finished_run, tmp_path / "copy")
    return tmp_path / "copy" / "spec.yaml", RunDir(tmp_path / "copy" / "run")


# --------------------------------------------------------------------------------------------- one writer


def test_a_second_writer_is_refused_naming_the_first_ones_pid(tmp_path):
    spec = spec_with_trainer(tmp_path, CARTPOLE, LONG)
    out = tmp_path / "run"
    first = subprocess.Popen(
        [sys.executable, "-m", "bfc.cli", "train", str(spec), "--out", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    try:
        run = RunDir(out)
        _wait_for(lambda: _running(run), what="the first training to start")
        rows_before = len(run.read_episodes())
        result = CliRunner().invoke(app, ["train", str(spec), "--out", str(out), "--resume"])
        assert result.exit_code == 2, result.output
        message = result.stderr
        assert "another process is writing this run directory" in message and f"PID {first.pid} " in message
        assert "\n" not in message.strip() and "Traceback" not in result.output
        assert first.poll() is None  # the first writer goes on, alone
        assert len(run.read_episodes()) >= rows_before  # the refused one dropped no rows (it truncates on resume)
    finally:
        _stop(first)
    with RunDir(out).hold():  # the kernel released the killed holder's lock: no stale lock
        pass


def test_the_lock_file_names_its_holder_and_is_not_reentrant(tmp_path):
    run = RunDir(tmp_path / "run")
    with run.hold():
        holder = json.loads(run.lock_file.read_text())
        assert holder["pid"] == os.getpid() and run.lock_holder().startswith(f"PID {os.getpid()} on ")
        with pytest.raises(BfcError, match=f"PID {os.getpid()} ") as info, run.hold():
            pass
        assert info.value.field == "--out"
    with run.hold():  # released on exit
        pass


# --------------------------------------------------------------------------------------------- runs only


def test_out_at_a_users_directory_is_refused_before_anything_is_written(tmp_path):
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    mine = tmp_path / "mine"
    (mine / "checkpoints").mkdir(parents=True)
    (mine / "notes.txt").write_text("my notes")
    (mine / "checkpoints" / "ckpt_128_steps.zip").write_bytes(b"not a checkpoint")  # a stray checkpoint
    before = sorted(p.relative_to(mine) for p in mine.rglob("*"))
    for resume in (False, True):
        with pytest.raises(BfcError, match="not a bfc run directory") as info:
            train(spec, out=mine, resume=resume)
        assert info.value.field == "--out" and "notes.txt" in info.value.message
    assert sorted(p.relative_to(mine) for p in mine.rglob("*")) == before  # no spec.yaml, lock, final/, ...
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(BfcError, match="not a directory"):
        train(spec, out=tmp_path / "a_file")


def test_which_existing_directories_are_usable(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    RunDir(empty).check_usable()
    RunDir(tmp_path / "missing").check_usable()
    executor = tmp_path / "executor"  # bfc compare writes the log (and Ray the worker's PID) before the run starts
    executor.mkdir()
    for name in EXECUTOR_FILES:
        (executor / name).write_text("x")
    assert PID_FILE in EXECUTOR_FILES
    RunDir(executor).check_usable()
    started = tmp_path / "started"  # a start cut short after the lock, before run.json
    started.mkdir()
    (started / LOCK_NAME).write_text("")
    (started / "spec.yaml").write_text("env: x\n")
    RunDir(started).check_usable()
    (executor / "data.csv").write_text("1,2\n")
    with pytest.raises(BfcError, match="data.csv"):
        RunDir(executor).check_usable()


def test_an_empty_existing_directory_may_be_used(tmp_path):
    trainer = {"algo": "sb3.ppo", "timesteps": 64, "hyperparameters": {"n_steps": 32, "batch_size": 16, "n_epochs": 1}}
    spec = spec_with_trainer(tmp_path, CARTPOLE, trainer)
    (tmp_path / "run").mkdir()
    run = train(spec, out=tmp_path / "run")
    assert run.read_info()["status"] == "finished"
    with pytest.raises(BfcError, match="--resume"):  # a run directory without --resume: refused, as before
        train(spec, out=tmp_path / "run")


# --------------------------------------------------------------------------------------------- checkpoints


def test_checkpoints_have_hashes_and_files_are_fsynced(tmp_path, finished_run, monkeypatch):
    run = RunDir(finished_run / "run")
    hashes = run.read_info()["checkpoint_sha256"]
    assert sorted(hashes) == ["ckpt_128_steps.zip", "ckpt_256_steps.zip"]  # the pruned ones are dropped
    assert hashes["ckpt_256_steps.zip"] == hashlib.sha256(run.checkpoint_path(256).read_bytes()).hexdigest()
    assert not list(run.root.rglob("*.tmp"))
    synced = []
    real_fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: synced.append(os.readlink(f"/proc/self/fd/{fd}")) or real_fsync(fd))
    target = tmp_path / "sub" / "model.bin"
    durable_save(target, lambda tmp: tmp.write_bytes(b"weights"))
    assert target.read_bytes() == b"weights"
    assert str(tmp_path / "sub" / ".model.bin.tmp") in synced and str(tmp_path / "sub") in synced  # file, directory


def test_a_truncated_newest_checkpoint_falls_back_to_the_previous_one(tmp_path, finished_run, capfd):
    spec, run = _copy_run(finished_run, tmp_path)
    newest = run.checkpoint_path(256)
    newest.write_bytes(newest.read_bytes()[: newest.stat().st_size // 2])  # a power cut after rename, say
    train(spec, out=run.root, timesteps=384, resume=True)
    info = run.read_info()
    assert info["status"] == "finished" and info["timesteps_done"] == 384
    assert "ckpt_256_steps.zip is corrupt" in info["warnings"][0]["message"]
    assert "ckpt_256_steps.zip is corrupt" in capfd.readouterr().err  # train.log under bfc compare
    assert (run.checkpoints / "ckpt_256_steps.zip.corrupt").is_file()
    steps = [r["timesteps"] for r in run.read_episodes()]
    assert steps == sorted(steps) and steps[-1] <= 384  # rows logged after ckpt_128 were dropped, then re-logged


def test_checkpoint_verification(tmp_path):
    run = RunDir(tmp_path / "run")
    run.write_info({"status": "running"})
    for step in (100, 200, 300):
        path = run.checkpoint_path(step, ".pt")
        path.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(path, "w") as archive:
            archive.writestr("data.pkl", os.urandom(4096))
        if step != 300:  # ckpt_300 has no hash, like a checkpoint of an older bfc
            run.seal_checkpoint(step, [path])
    assert run.resume_checkpoint() == (300, run.checkpoint_path(300, ".pt"))  # an intact zip without hashes
    run.checkpoint_path(300, ".pt").write_bytes(b"PK\x03\x04 truncated")
    assert run.resume_checkpoint() == (200, run.checkpoint_path(200, ".pt"))  # no hash and a broken zip
    changed = bytearray(run.checkpoint_path(200, ".pt").read_bytes())
    changed[100] ^= 1  # a flipped bit inside the zip's data: the hash says so
    run.checkpoint_path(200, ".pt").write_bytes(bytes(changed))
    assert run.resume_checkpoint()[0] == 100
    assert sorted(p.name for p in run.checkpoints.iterdir()) == [
        "ckpt_100_steps.pt", "ckpt_200_steps.pt.corrupt", "ckpt_300_steps.pt.corrupt",
    ]  # fmt: skip
    assert len(run.read_info()["warnings"]) == 2
    run.checkpoint_path(100, ".pt").write_bytes(b"")
    with pytest.raises(BfcError, match="every checkpoint of the run is corrupt"):
        run.resume_checkpoint()
    assert run.resume_checkpoint() is None  # all set aside: no checkpoint left


# --------------------------------------------------------------------------------------------- status


def test_a_finished_run_without_its_final_policy_reads_as_interrupted_and_resumes(tmp_path, finished_run):
    spec, run = _copy_run(finished_run, tmp_path)
    assert run.read_info()["status"] == "finished"
    run.final_model.unlink()
    info = run.read_info()
    assert info["status"] == "interrupted" and info["status_recorded"] == "finished"
    assert "final/model.zip is missing" in info["status_note"]
    assert json.loads(run.info.read_text())["status"] == "finished"  # the file itself is left as written
    record = read_run(run.root, "exponential", 0, evaluate=False)
    assert record.state != "finished" and "interrupted" in record.detail
    train(spec, out=run.root, resume=True)  # the same command writes the final policy again
    assert run.final_model.is_file() and run.read_info()["status"] == "finished"


def test_an_evaluation_is_stale_by_the_policy_it_evaluated_not_by_file_times(tmp_path, finished_run):
    """A git checkout gives every file its checkout time; only a new final policy makes an evaluation stale."""
    spec, run = _copy_run(finished_run, tmp_path)
    summary = evaluate_run(run.root, episodes=1)
    assert summary["model_sha256"] == hashlib.sha256(run.final_model.read_bytes()).hexdigest()
    assert run.read_info()["final_sha256"] == summary["model_sha256"]
    os.utime(run.final_model)  # the policy "newer" than its evaluation, as after a checkout
    assert not run.eval_is_stale()
    train(spec, out=run.root, timesteps=2 * TINY_TRAINER["timesteps"], resume=True)  # a longer run: a new policy
    assert run.eval_is_stale()
    assert read_run(run.root, "exponential", 0).eval_summary["model_sha256"] == run.read_info()["final_sha256"]
    assert not run.eval_is_stale()  # read_run evaluated the new policy


def test_an_evaluation_written_before_the_digest_existed_is_current_until_a_new_finish(tmp_path, finished_run):
    spec, run = _copy_run(finished_run, tmp_path)
    evaluate_run(run.root, episodes=1)
    legacy = json.loads(run.eval_summary.read_text())
    del legacy["model_sha256"]
    run.eval_summary.write_text(json.dumps(legacy))
    info = json.loads(run.info.read_text())
    del info["final_sha256"]  # run.json as bfc wrote it before the digest existed
    run.info.write_text(json.dumps(info))
    os.utime(run.final_model)
    assert not run.eval_is_stale()
    run.eval_summary.write_text(json.dumps(legacy | {"model": "checkpoints/ckpt_128_steps.zip"}))
    assert run.eval_is_stale()  # it evaluated a checkpoint, not the final policy
    run.eval_summary.write_text(json.dumps(legacy))
    train(spec, out=run.root, timesteps=2 * TINY_TRAINER["timesteps"], resume=True)
    assert run.eval_is_stale()  # the finish recorded the digest of a policy the old summary never saw


# --------------------------------------------------------------------------------------------- disk full


def _disk_full(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_disk_full_on_run_json_is_a_clear_error_and_leaves_no_temp_file(tmp_path, monkeypatch):
    run = RunDir(tmp_path / "run")
    run.write_info({"status": "running", "timesteps_done": 10})
    monkeypatch.setattr(os, "write", _disk_full)
    with pytest.raises(BfcError, match="the disk is full: cannot write run.json") as info:
        run.update_info(timesteps_done=20)
    monkeypatch.undo()
    assert "--resume" in info.value.fix
    assert run.read_info()["timesteps_done"] == 10  # the old run.json, whole
    assert sorted(p.name for p in run.root.iterdir()) == ["run.json"]


def test_disk_full_on_an_append_leaves_no_torn_row(tmp_path, monkeypatch):
    run = RunDir(tmp_path / "run")
    run.root.mkdir()
    run.append_episodes([{"timesteps": 1, "r": 1.0}])
    real_write = os.write

    def half_then_full(fd, data):
        if len(data) > 10:
            return real_write(fd, bytes(data[: len(data) // 2]))  # a short write; the next one fails
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "write", half_then_full)
    with pytest.raises(BfcError, match="the disk is full"):
        run.append_episodes([{"timesteps": 2, "r": 2.0}, {"timesteps": 3, "r": 3.0}])
    monkeypatch.undo()
    run.append_episodes([{"timesteps": 4, "r": 4.0}])
    assert [r["timesteps"] for r in run.read_episodes()] == [1, 4]  # row 4 not glued to half of row 2


def test_disk_full_on_a_checkpoint_is_a_clear_error_and_leaves_no_temp_file(tmp_path):
    def partial_then_full(tmp: Path) -> None:
        tmp.write_bytes(b"half a checkpoint")
        raise OSError(errno.ENOSPC, "No space left on device")

    target = tmp_path / "checkpoints" / "ckpt_128_steps.zip"
    with pytest.raises(BfcError, match="the disk is full: cannot write ckpt_128_steps.zip"):
        durable_save(target, partial_then_full)
    assert list((tmp_path / "checkpoints").iterdir()) == []


def test_disk_full_during_training_is_exit_2_without_temp_files(tmp_path, monkeypatch):
    import stable_baselines3.common.base_class as base_class

    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    out = tmp_path / "run"

    def save_half(path, *args, **kwargs):  # SB3's model.save writes its zip, then the disk fills up
        Path(path).write_bytes(b"PK half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(base_class, "save_to_zip_file", save_half)
    result = CliRunner().invoke(app, ["train", str(spec), "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert "the disk is full: cannot write ckpt_128_steps.zip" in result.stderr
    assert "Traceback" not in result.output
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    assert RunDir(out).latest_checkpoint() is None and RunDir(out).read_info()["status"] == "running"


def test_a_row_torn_by_a_kill_does_not_swallow_the_next_one(tmp_path):
    run = RunDir(tmp_path / "run")
    run.root.mkdir()
    run.episodes_jsonl.write_text('{"timesteps": 1}\n{"timesteps": 2, "ret')  # killed mid-write
    run.append_episodes([{"timesteps": 3}])
    assert [r["timesteps"] for r in run.read_episodes()] == [1, 3]


def test_disk_full_on_an_rsl_rl_checkpoint_is_a_clear_error(tmp_path, monkeypatch):
    # torch.save(path) reports a failed write as a RuntimeError; bfc saves through a Python file, so it is an OSError.
    import io
    from types import SimpleNamespace

    import torch

    from bfc.train.rsl_rl import _save_checkpoint

    real_open = Path.open

    class FillsUp(io.RawIOBase):
        def __init__(self, path: Path) -> None:
            self.file = real_open(path, "wb")

        def writable(self) -> bool:
            return True

        def write(self, data) -> int:
            self.file.write(bytes(data[:10]))
            raise OSError(errno.ENOSPC, "No space left on device")

        def close(self) -> None:
            self.file.close()
            super().close()

    monkeypatch.setattr(
        Path, "open", lambda self, mode="r", *a, **k: FillsUp(self) if "w" in mode else real_open(self, mode, *a, **k)
    )
    runner = SimpleNamespace(alg=SimpleNamespace(save=lambda: {"w": torch.zeros(1000)}), current_learning_iteration=3)
    target = tmp_path / "checkpoints" / "ckpt_96_steps.pt"
    with pytest.raises(BfcError, match="the disk is full: cannot write ckpt_96_steps.pt"):
        _save_checkpoint(runner, target, {"timesteps": 96})
    assert list(target.parent.iterdir()) == []
