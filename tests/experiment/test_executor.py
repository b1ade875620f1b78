"""bfc compare on the local and Ray backends: same layout, a killed Ray worker resumes, failures are marked."""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bfc.cli import app
from bfc.errors import BfcError
from bfc.experiment.compare import RunRequest, compare
from bfc.experiment.executor import make_executor
from bfc.experiment.jobs import PID_FILE
from bfc.experiment.local_executor import LocalExecutor
from bfc.experiment.ray_executor import RayExecutor
from bfc.store.rundir import RunDir

from ..train.test_train import CARTPOLE, spec_with_trainer
from .test_sweep import TINY_TRAINER

TINY = TINY_TRAINER
LONG = TINY | {"timesteps": 4096}
"""Long enough (a few seconds of training) to be killed after its first checkpoint and before it finishes."""


@pytest.fixture(scope="module")
def ray_instance():
    """One local Ray instance for the tests that do not check start-up itself (start-up costs seconds)."""
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False)
    yield ray
    ray.shutdown()


def _layout(out: Path) -> set[str]:
    """Relative paths under a compare directory; TensorBoard event names (host, time) reduced to their folder."""
    paths = set()
    for path in out.rglob("*"):
        rel = path.relative_to(out).as_posix()
        paths.add(rel.split("/tb/")[0] + "/tb" if "/tb/" in rel else rel)
    return paths


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    """Running, not a zombie (a zombie is dead; PID 1 of some containers never reaps orphans)."""
    try:
        return " Z " not in Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1][:4]
    except OSError:
        return False


def test_ray_compare_writes_the_same_layout_as_local(tmp_path):
    ray = pytest.importorskip("ray")
    assert not ray.is_initialized()
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY)
    local = compare(spec, tmp_path / "local", seeds=[0], variants=["vanilla", "exp"], jobs=2)
    remote = compare(spec, tmp_path / "ray", seeds=[0], variants=["vanilla", "exp"], backend="ray")
    assert local == remote == {"vanilla/seed_0": 0, "exponential/seed_0": 0}
    assert not ray.is_initialized()  # the instance compare started is shut down again

    assert _layout(tmp_path / "local") == _layout(tmp_path / "ray")
    assert (tmp_path / "ray" / "report.md").is_file()
    request = json.loads((tmp_path / "ray" / "compare.json").read_text())
    assert request["backend"] == "ray" and request["jobs"] is None
    assert request["executor"] == {"backend": "ray", "address": None, "cpus_per_run": 1.0, "gpus_per_run": 0.0}
    assert request["results"]["exponential/seed_0"] == {"exit_code": 0, "attempts": 1, "error": None}
    assert json.loads((tmp_path / "local" / "compare.json").read_text())["executor"] == {"backend": "local", "jobs": 2}
    log = (tmp_path / "ray" / "vanilla" / "seed_0" / "train.log").read_text()
    assert log.startswith("--- ") and "attempt 1 (ray worker " in log
    assert "--backend ray --cpus-per-run 1" in (tmp_path / "ray" / "report.md").read_text()


def test_killed_ray_worker_is_retried_and_resumes(tmp_path, ray_instance):
    spec = spec_with_trainer(tmp_path, CARTPOLE, LONG)
    out = tmp_path / "cmp"
    run = RunDir(out / "vanilla" / "seed_0")
    killed: dict[str, object] = {}

    def kill_after_first_checkpoint() -> None:
        deadline = time.time() + 120
        while time.time() < deadline:
            pid_file = run.root / PID_FILE
            if pid_file.is_file() and run.latest_checkpoint() is not None:
                pid = int(pid_file.read_text())
                killed.update(pid=pid, step=run.latest_checkpoint()[0], children=_children(pid))
                os.kill(pid, signal.SIGKILL)
                return
            time.sleep(0.05)

    killer = threading.Thread(target=kill_after_first_checkpoint)
    killer.start()
    results = compare(spec, out, seeds=[0], variants=["vanilla", "exp"], backend="ray", retries=0)
    killer.join()

    assert killed, "the run never wrote a checkpoint"
    assert killed["children"], "the Ray worker had no bfc train child"
    assert not any(_alive(pid) for pid in killed["children"])  # PR_SET_PDEATHSIG: no orphan training
    assert results == {"vanilla/seed_0": 0, "exponential/seed_0": 0}  # retried by Ray, not by --retries
    info = run.read_info()
    assert info["status"] == "finished" and info["timesteps_done"] == LONG["timesteps"]
    log = (run.root / "train.log").read_text()
    heads = [line for line in log.splitlines() if line.startswith("--- ")]
    assert len(heads) == 2 and f"after lost worker {killed['pid']}" in heads[1]
    resumed = int(log.split("resumed from ckpt_")[1].split("_")[0])
    assert resumed >= killed["step"]
    assert not (run.root / PID_FILE).exists()
    assert (out / "report.md").is_file()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"]["vanilla"]["0"]["state"] == "finished"


def test_ray_sweep_records_the_backend(tmp_path, ray_instance):
    from bfc.experiment.sweep import sweep

    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY)
    ranked = sweep(spec, tmp_path / "sweep", ["delta.a=0.5"], seeds=[0], backend="ray", cpus_per_run=0.5)
    assert [(p["rank"], p["status"]) for p in ranked] == [(1, "finished")]
    record = ranked[0]["runs"][0]
    assert record["exit_code"] == 0 and record["attempts"] == 1 and record["timesteps_done"] == TINY["timesteps"]
    data = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert data["request"]["backend"] == "ray" and data["request"]["executor"]["cpus_per_run"] == 0.5
    assert "did not finish" not in (tmp_path / "sweep" / "ranking.md").read_text()


def _break(monkeypatch: pytest.MonkeyPatch, variant: str) -> None:
    """Make every attempt of ``variant``'s runs fail the way a broken training does: an error line, exit 3."""
    command = RunRequest.command

    def broken(self: RunRequest, spec: Path, timesteps: int | None, stop_at: float | None = None) -> list[str]:
        if self.variant != variant:
            return command(self, spec, timesteps, stop_at)
        return [sys.executable, "-c", "import sys; print('error: broken on purpose'); sys.exit(3)"]

    monkeypatch.setattr(RunRequest, "command", broken)


@pytest.mark.parametrize("backend", ["local", "ray"])
def test_a_run_that_never_finishes_is_marked_in_the_report(tmp_path, monkeypatch, backend, request):
    if backend == "ray":
        request.getfixturevalue("ray_instance")
    _break(monkeypatch, "exponential")
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY)
    out = tmp_path / "cmp"
    results = compare(spec, out, seeds=[0], variants=["vanilla", "exp"], backend=backend, retries=1)
    assert results == {"vanilla/seed_0": 0, "exponential/seed_0": 3}
    assert json.loads((out / "compare.json").read_text())["results"]["exponential/seed_0"]["attempts"] == 2
    md = (out / "report.md").read_text()
    row = "| exponential | 0 | **failed** | 0/256 | 3 | 2 | exit 3 after 2 attempt(s): broken on purpose |"
    assert row in md
    summary = json.loads((out / "summary.json").read_text())
    assert summary["table"]["vanilla"]["seeds_evaluated"] == [0]  # the finished variant is still reported
    assert summary["table"]["exponential"]["seeds_finished"] == []
    assert (out / "exponential" / "seed_0" / "train.log").read_text().count("--- ") == 2


def test_backend_options_are_checked():
    assert isinstance(make_executor("local", jobs=3), LocalExecutor)
    ray_executor = make_executor("ray", cpus_per_run=2, gpus_per_run=0.5, address="10.0.0.5:6379")
    assert isinstance(ray_executor, RayExecutor) and ray_executor.cpus_per_run == 2.0
    for kwargs in ({"address": "x:1"}, {"cpus_per_run": 1.0}, {"gpus_per_run": 1.0}):
        with pytest.raises(BfcError, match="only apply to --backend ray"):
            make_executor("local", **kwargs)
    with pytest.raises(BfcError, match="--jobs only applies to --backend local"):
        make_executor("ray", jobs=2)
    with pytest.raises(BfcError, match="unknown backend"):
        make_executor("slurm")


def test_missing_ray_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    with pytest.raises(BfcError) as info:
        make_executor("ray").start()
    assert info.value.fix == 'pip install "bfc[ray]"' and info.value.field == "--backend"


def test_cli_rejects_bad_backend_combinations(tmp_path):
    pytest.importorskip("ray")
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY)
    runner = CliRunner()
    out = tmp_path / "out"
    cases = [
        (["compare", str(spec), "--backend", "ray", "--address", "127.0.0.1:1"], "no Ray cluster answers at"),
        (["compare", str(spec), "--backend", "ray", "--address", "nonsense"], "cannot read Ray address"),
        (["compare", str(spec), "--address", "127.0.0.1:6379"], "--address only apply to --backend ray"),
        (["compare", str(spec), "--backend", "ray", "--jobs", "2"], "--jobs only applies to --backend local"),
        (["compare", str(spec), "--backend", "ray", "--cpus-per-run", "64"], "more than the"),
        (["compare", str(spec), "--backend", "dask"], "unknown backend 'dask'"),
        (["sweep", str(spec), "--param", "delta.a=1", "--gpus-per-run", "1"], "only apply to --backend ray"),
        (["sweep", str(spec), "--param", "delta.a=1", "--backend", "ray", "--address", "127.0.0.1:1"], "no Ray"),
    ]
    for args, message in cases:
        result = runner.invoke(app, [*args, "--out", str(out), "--seeds", "0", "--timesteps", "64"])
        assert result.exit_code == 2, (args, result.output)
        error = next(line for line in result.stderr.splitlines() if line.startswith("error: "))  # one paragraph
        assert message in error and "Traceback" not in result.output, (args, result.output)
        assert not out.exists(), args  # nothing was written before the error
