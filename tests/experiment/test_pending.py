"""``bfc compare/sweep --pending``: the runs a rerun would still train, read from run.json, nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import yaml
from typer.testing import CliRunner

from bfc.cli import app
from bfc.experiment.jobs import Executor, JobResult
from bfc.experiment.pending import compare_pending, run_left, sweep_pending
from bfc.experiment.sweep import sweep

REPO = Path(__file__).resolve().parents[2]


def _spec(tmp_path: Path, timesteps: int = 256) -> Path:
    raw = yaml.safe_load((REPO / "specs/cartpole/exponential.yaml").read_text(encoding="utf-8"))
    raw["trainer"] = {"algo": "sb3.ppo", "timesteps": timesteps, "num_envs": 1, "eval_episodes": 1,
                      "hyperparameters": {"n_steps": 64, "batch_size": 32, "n_epochs": 1}}  # fmt: skip
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


def _run(root: Path, status: str, done: int, *, with_policy: bool = True) -> None:
    """A run directory as ``bfc train`` leaves it: run.json and (when ``with_policy``) the final policy."""
    root.mkdir(parents=True)
    info = {"status": status, "timesteps_done": done, "timesteps": 256, "final_model": "final/model.zip"}
    (root / "run.json").write_text(json.dumps(info), encoding="utf-8")
    if with_policy:
        (root / "final").mkdir()
        (root / "final" / "model.zip").write_bytes(b"policy")


def test_each_kind_of_unfinished_run_is_listed_in_plan_order(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    _run(out / "vanilla" / "seed_0", "finished", 256)
    _run(out / "exponential" / "seed_0", "finished", 256, with_policy=False)  # damaged: a resume trains it again
    _run(out / "vanilla" / "seed_1", "running", 128)
    _run(out / "exponential" / "seed_1", "interrupted", 192, with_policy=False)
    (out / "exponential" / "seed_1" / "checkpoints").mkdir()
    (out / "exponential" / "seed_1" / "checkpoints" / "ckpt_128_steps.zip").write_bytes(b"ckpt")
    # A rerun starts at the newest checkpoint (0 without one), whatever run.json's timesteps_done says: on a new
    # machine the run directories come from git, their checkpoints do not.
    assert compare_pending(_spec(tmp_path), out, [0, 1, 2], ["vanilla", "exp"]) == [
        "exponential/seed_0: interrupted, 256 steps done but no checkpoint, resumes at 0 of 256 steps",
        "vanilla/seed_1: running, 128 steps done but no checkpoint, resumes at 0 of 256 steps",
        "exponential/seed_1: interrupted, resumes at 128 of 256 steps",
        "vanilla/seed_2: missing",
        "exponential/seed_2: missing",
    ]
    # A larger budget (the command's --timesteps, or the spec's) makes the finished run pending again.
    assert compare_pending(_spec(tmp_path), out, [0], ["vanilla"], timesteps=512) == [
        "vanilla/seed_0: finished, 256 steps done but no checkpoint, resumes at 0 of 512 steps"
    ]
    assert compare_pending(_spec(tmp_path, timesteps=300), out, [1], ["exp"])[0].endswith("at 128 of 300 steps")
    assert run_left(out / "vanilla" / "seed_0", 256) is None


class _FinishingExecutor(Executor):
    """Trains nothing: records the jobs' keys and leaves each a finished run with its final policy."""

    backend = "local"

    def __init__(self) -> None:
        self.keys: list[str] = []

    def describe(self) -> dict:
        return {"backend": "local", "jobs": 1}

    def run(self, jobs, retries=0):
        for job in jobs:
            self.keys.append(job.key)
            _run(job.run_dir, "finished", 256)
            yield JobResult(job.key, 0, 1)


def test_sweep_pending_names_the_runs_sweep_trains(tmp_path: Path, monkeypatch) -> None:
    import bfc.experiment.sweep as module

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(module, "_evaluate", lambda run_dir, episodes: {"episodes": 1, "mean": {}, "std": {}})
    spec, out, grid = _spec(tmp_path), tmp_path / "sweep", ["delta.a=0.01,0.1", "hdot=analytic,difference"]
    before = sweep_pending(spec, out, grid, [0, 1])
    executor = _FinishingExecutor()
    sweep(spec, out, grid, seeds=[0, 1], executor=executor)
    assert before == [f"{key}: missing" for key in executor.keys] and len(before) == 8
    assert sweep_pending(spec, out, grid, [0, 1]) == []
    seed_2 = [key.replace("/seed_0", "/seed_2") + ": missing" for key in executor.keys[:4]]
    assert executor.keys[0].endswith("/seed_0") and sweep_pending(spec, out, grid, [0, 2]) == seed_2


def test_the_cli_prints_the_pending_runs_and_writes_nothing(tmp_path: Path) -> None:
    spec, out = _spec(tmp_path), tmp_path / "never-written"
    result = CliRunner().invoke(app, ["compare", str(spec), "--seeds", "0", "--variants", "vanilla", "--out",
                                      str(out), "--pending"])  # fmt: skip
    assert result.exit_code == 0 and result.stdout == "vanilla/seed_0: missing\n" and not out.exists()
    result = CliRunner().invoke(app, ["sweep", str(spec), "--param", "gamma=1,2", "--out", str(out), "--pending"])
    assert result.exit_code == 0 and result.stdout.splitlines() == [f"gamma={g}/seed_0: missing" for g in (1, 2)]
    assert not out.exists()
    bad = CliRunner().invoke(app, ["compare", str(spec), "--variants", "bogus", "--out", str(out), "--pending"])
    assert bad.exit_code == 2 and "unknown variants" in bad.output and not out.exists()
