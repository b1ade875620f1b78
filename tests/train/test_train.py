"""Smoke trainings of each trainer (a few hundred steps), resume after SIGKILL, safe checkpoints, evaluate."""

import json
import os
import signal
import subprocess
import sys
import time
import zipfile

import pytest
import torch
import yaml

from bfc.errors import BfcError
from bfc.evaluate.evaluate import evaluate_run
from bfc.experiment.compare import parse_seeds, plan_runs
from bfc.spec import load_spec
from bfc.store.rundir import RunDir
from bfc.train.run import train
from bfc.train.variants import make_variant

from ..conftest import SPECS

CARTPOLE = (SPECS / "cartpole/exponential.yaml").read_text()
HOPPER = (SPECS / "walkers/hopper-exp.yaml").read_text()


def spec_with_trainer(tmp_path, text, trainer, name="spec.yaml"):
    raw = yaml.safe_load(text)
    raw["trainer"] = trainer
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.mark.parametrize("algo", ["sb3.td3", "sb3.sac"])
def test_off_policy_smoke(tmp_path, algo):
    trainer = {
        "algo": algo,
        "timesteps": 300,
        "checkpoint_every": 150,
        "action_noise": 0.1,
        "hyperparameters": {"learning_starts": 100, "batch_size": 32, "buffer_size": 1000},
        "policy_kwargs": {"net_arch": [16, 16]},
    }
    spec = spec_with_trainer(tmp_path, HOPPER, trainer)
    run = train(spec, out=tmp_path / "run", seed=1)
    info = run.read_info()
    assert info["status"] == "finished" and info["timesteps_done"] == 300
    assert run.final_model.is_file() and (run.checkpoints / "ckpt_300_steps.buffer.pkl").is_file()
    assert {p.name for p in run.checkpoints.glob("*.zip")} == {"ckpt_150_steps.zip", "ckpt_300_steps.zip"}
    rows = run.read_episodes()
    assert rows and {"return_vanilla", "return_barrier/joint_angles", "energy", "mean_velocity"} <= set(rows[0])
    assert run.episodes_csv.read_text().splitlines()[0].startswith("timesteps,")
    assert any(run.tensorboard.rglob("events.out.tfevents*"))
    assert info["versions"]["stable-baselines3"] != "not installed"
    # The checkpoint's tensors load with torch.load(weights_only=True).
    with zipfile.ZipFile(run.final_model) as archive:
        archive.extract("policy.pth", tmp_path)
    state = torch.load(tmp_path / "policy.pth", weights_only=True)
    assert any(key.startswith("actor") for key in state)


def test_ppo_smoke_and_evaluate(tmp_path):
    trainer = {
        "algo": "sb3.ppo",
        "timesteps": 256,
        "num_envs": 2,
        "checkpoint_every": 128,
        "eval_episodes": 2,
        "hyperparameters": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
    }
    spec = spec_with_trainer(tmp_path, CARTPOLE, trainer)
    run = train(spec, out=tmp_path / "run", variant="vanilla")
    assert run.read_info()["shaping"] is False
    summary = evaluate_run(run.root)
    assert summary["episodes"] == 2 and len(summary["per_episode"]) == 2
    assert summary["mean"]["return_vanilla"] > 0
    stabilise = summary["stabilise"]
    assert len(stabilise["angles"]) == len(stabilise["energy_abs"]) == 13
    assert (run.root / "eval/episodes.csv").is_file()


RSL_RL_POINT_MASS = (
    "env: {id: bfc/PointMass, kwargs: {max_episode_length: 30}}\nrobot: env\nbarriers:\n"
    "  - {name: arena, type: exponential, joints: all, bounds: {from: robot, soft_factor: 0.9},"
    " delta: {a: 0.1, b: 10.0}}\n"
)
RSL_RL_TINY = {
    "algo": "rsl_rl.ppo",
    "num_envs": 8,
    "timesteps": 256,
    "checkpoint_every": 128,
    "hyperparameters": {"num_steps_per_env": 16, "actor": {"hidden_dims": [8]}, "critic": {"hidden_dims": [8]}},
}


def test_rsl_rl_smoke_and_resume(tmp_path):
    spec = spec_with_trainer(tmp_path, RSL_RL_POINT_MASS, RSL_RL_TINY)
    run = train(spec, out=tmp_path / "run", timesteps=128)
    assert run.read_info()["timesteps_done"] == 128
    state = torch.load(run.checkpoint_path(128, ".pt"), weights_only=True)
    assert state["iterations_done"] == 1 and "actor_state_dict" in state
    run = train(spec, out=tmp_path / "run", timesteps=256, resume=True)
    assert run.read_info()["timesteps_done"] == 256
    assert torch.load(run.root / "final/model.pt", weights_only=True)["iterations_done"] == 2
    assert all(row["timesteps"] <= 256 for row in run.read_episodes())


def test_existing_run_needs_resume_and_the_same_seed(tmp_path):
    trainer = {"algo": "sb3.ppo", "timesteps": 64, "hyperparameters": {"n_steps": 32, "batch_size": 16, "n_epochs": 1}}
    spec = spec_with_trainer(tmp_path, CARTPOLE, trainer)
    train(spec, out=tmp_path / "run")
    with pytest.raises(BfcError, match="--resume"):
        train(spec, out=tmp_path / "run")
    with pytest.raises(BfcError, match="different spec or seed"):
        train(spec, out=tmp_path / "run", seed=5, resume=True)


def test_resume_accepts_a_comment_edit_of_the_spec_but_not_a_changed_value(tmp_path):
    """The spec text's digest is in the hash; an edit that resolves to the same training still resumes."""
    trainer = {"algo": "sb3.ppo", "timesteps": 64, "hyperparameters": {"n_steps": 32, "batch_size": 16, "n_epochs": 1}}
    spec = spec_with_trainer(tmp_path, CARTPOLE, trainer)
    train(spec, out=tmp_path / "run", timesteps=32)
    spec.write_text("# measured: this comment was added after the run started\n" + spec.read_text())
    run = train(spec, out=tmp_path / "run", timesteps=64, resume=True)
    assert run.read_info()["timesteps_done"] == 64
    assert not run.spec.read_text().startswith("# measured")  # the run keeps the spec it was started with
    spec.write_text(spec.read_text().replace("timesteps: 64", "timesteps: 96"))  # the budget alone, as --timesteps
    assert "timesteps: 96" in spec.read_text()
    assert train(spec, out=tmp_path / "run", resume=True).read_info()["timesteps_done"] == 96
    before = spec.read_text()
    spec.write_text(before.replace("n_epochs: 1", "n_epochs: 2"))  # any other trainer field is what is trained
    with pytest.raises(BfcError, match="different spec or seed"):
        train(spec, out=tmp_path / "run", timesteps=128, resume=True)
    spec.write_text(before)
    spec.write_text(spec.read_text().replace("gamma: 1.0", "gamma: 0.98"))  # the barrier's gamma
    assert "gamma: 0.98" in spec.read_text()
    with pytest.raises(BfcError, match="different spec or seed"):
        train(spec, out=tmp_path / "run", timesteps=128, resume=True)
    lock = json.loads(run.lock.read_text())  # a lock edited to agree with a changed spec is not trusted
    lock["resolved"]["barriers"][0]["gamma"] = 0.5
    run.lock.write_text(json.dumps(lock))
    spec.write_text(spec.read_text().replace("gamma: 0.98", "gamma: 0.5"))
    with pytest.raises(BfcError, match="hash does not match"):
        train(spec, out=tmp_path / "run", timesteps=128, resume=True)


def test_td3_on_discrete_actions_is_a_clear_error(tmp_path):
    spec = spec_with_trainer(tmp_path, CARTPOLE, {"algo": "sb3.td3", "timesteps": 10})
    with pytest.raises(BfcError, match="needs continuous actions"):
        train(spec, out=tmp_path / "run")


def test_trainer_section_is_validated(tmp_path):
    spec = spec_with_trainer(tmp_path, CARTPOLE, {"algo": "sb3.dqn"})
    with pytest.raises(BfcError, match="trainer.algo"):
        train(spec, out=tmp_path / "run")


def test_sigkill_loses_at_most_one_checkpoint_interval_and_resume_continues(tmp_path):
    trainer = {
        "algo": "sb3.ppo",
        "timesteps": 200_000,
        "checkpoint_every": 512,
        "hyperparameters": {"n_steps": 256, "batch_size": 64, "n_epochs": 1},
    }
    spec = spec_with_trainer(tmp_path, CARTPOLE, trainer)
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "bfc.cli", "train", str(spec), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    run = RunDir(out)
    deadline = time.time() + 120
    while time.time() < deadline and not (run.exists() and run.read_info().get("timesteps_done", 0) >= 1024):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    step, _ = run.latest_checkpoint()
    assert step >= 1024
    rows_before = run.read_episodes()
    run = train(spec, out=out, timesteps=step + 512, resume=True)
    info = run.read_info()
    assert info["status"] == "finished" and info["timesteps_done"] >= step + 512
    rows = run.read_episodes()
    timesteps = [r["timesteps"] for r in rows]
    assert timesteps == sorted(timesteps)  # rows after the checkpoint were dropped, then re-logged in order
    assert [r for r in rows if r["timesteps"] <= step] == [r for r in rows_before if r["timesteps"] <= step]


def test_a_run_stopped_before_its_first_checkpoint_starts_over_without_its_old_rows(tmp_path):
    """Its steps are trained again from the start, so the rows it had logged must go (else they are counted twice),
    and so must its TensorBoard event files (else TensorBoard draws the lost attempt over the new one) and its
    wall time (else the report's wall time counts the lost attempt's)."""
    ppo = {"n_steps": 64, "batch_size": 32, "n_epochs": 1}
    sb3_trainer = {"algo": "sb3.ppo", "timesteps": 128, "checkpoint_every": 100_000, "hyperparameters": ppo}
    sb3 = spec_with_trainer(tmp_path, CARTPOLE, sb3_trainer)
    rsl = tmp_path / "rsl"
    rsl.mkdir()
    rsl_rl = spec_with_trainer(rsl, RSL_RL_POINT_MASS, RSL_RL_TINY)
    for spec, out in ((sb3, tmp_path / "sb3-run"), (rsl_rl, tmp_path / "rsl-run")):
        run = train(spec, out=out)
        rows = run.read_episodes()
        assert rows
        old_events = set(run.tensorboard.rglob("*tfevents*"))
        lost_seconds = run.read_info()["wall_time_s"]
        assert old_events and lost_seconds > 0, out.name
        for path in run.checkpoints.glob("*"):  # as if killed before its first checkpoint
            path.unlink()
        run.update_info(status="running")
        rerun = train(spec, out=out, timesteps=256, resume=True)
        timesteps = [r["timesteps"] for r in rerun.read_episodes()]
        assert rerun.read_info()["status"] == "finished" and timesteps == sorted(timesteps), out.name
        new_events = set(rerun.tensorboard.rglob("*tfevents*"))
        assert new_events and not new_events & old_events, out.name
        # Its wall time is the new attempt's; the lost one's stays on record apart.
        info = rerun.read_info()
        assert info["wall_time_lost_s"] == lost_seconds and info["wall_time_s"] > 0, out.name


def test_variants_swap_the_kernel_and_keep_everything_else():
    loaded = load_spec(SPECS / "walkers/halfcheetah-exp.yaml")
    quad = make_variant(loaded, "quad")
    barrier = quad.loaded.spec.barriers[0]
    assert barrier.type == "quadratic" and barrier.delta.a == loaded.spec.barriers[0].delta.a and quad.shaping
    assert quad.loaded.spec.trainer == loaded.spec.trainer and quad.loaded.spec.env == loaded.spec.env
    vanilla = make_variant(loaded, "vanilla")
    assert vanilla.shaping is False and vanilla.loaded is loaded
    exp = make_variant(load_spec(SPECS / "walkers/halfcheetah-quad.yaml"), "exponential")
    assert exp.loaded.spec.barriers[0].delta.b == 10.0
    with pytest.raises(BfcError, match="unknown variant"):
        make_variant(loaded, "cubic")


def test_seed_parsing_and_run_plan(tmp_path):
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("0-2,9") == [0, 1, 2, 9]
    for bad in ("a", "3-1", "1,1", "-1"):
        with pytest.raises(BfcError):
            parse_seeds(bad)
    runs = plan_runs(tmp_path, ["vanilla", "exp"], [0, 1])
    assert [(r.variant, r.seed) for r in runs] == [
        ("vanilla", 0),
        ("exponential", 0),
        ("vanilla", 1),
        ("exponential", 1),
    ]
    assert runs[1].out == tmp_path / "exponential" / "seed_0"


def test_compare_json_written(tmp_path):
    from bfc.experiment.compare import compare

    trainer = {
        "algo": "sb3.ppo",
        "timesteps": 64,
        "eval_episodes": 1,
        "hyperparameters": {"n_steps": 32, "batch_size": 16, "n_epochs": 1},
    }
    spec = spec_with_trainer(tmp_path, CARTPOLE, trainer)
    results = compare(spec, tmp_path / "cmp", seeds=[0], variants=["vanilla", "exp"], jobs=2, report=False)
    assert results == {"vanilla/seed_0": 0, "exponential/seed_0": 0}
    request = json.loads((tmp_path / "cmp/compare.json").read_text())
    assert request["variants"] == ["vanilla", "exponential"] and request["seeds"] == [0]
