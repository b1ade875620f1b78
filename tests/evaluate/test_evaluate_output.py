"""``bfc evaluate`` of an rsl-rl run prints its table, and rsl-rl's own messages go to ``<run>/eval/eval.log``."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from bfc.cli import app
from bfc.train.run import train

POINT_MASS = {
    "env": {"id": "bfc/PointMass", "kwargs": {"max_episode_length": 30}},
    "robot": "env",
    "barriers": [
        {
            "name": "arena",
            "type": "exponential",
            "joints": "all",
            "bounds": {"from": "robot", "soft_factor": 0.9},
            "delta": {"a": 0.1, "b": 10.0},
        }
    ],
    "trainer": {
        "algo": "rsl_rl.ppo",
        "num_envs": 8,
        "timesteps": 128,
        "checkpoint_every": 128,
        "eval_episodes": 2,
        "hyperparameters": {"num_steps_per_env": 16, "actor": {"hidden_dims": [8]}, "critic": {"hidden_dims": [8]}},
    },
}

# What rsl-rl-lib prints while an OnPolicyRunner is built (its observation sets and both models' reprs).
RSL_RL_CHATTER = ("Resolved observation sets", "Actor Model", "Critic Model", "Linear(in_features")


@pytest.fixture(scope="module")
def rsl_rl_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("rsl")
    spec = root / "spec.yaml"
    spec.write_text(yaml.safe_dump(POINT_MASS))
    return train(spec, out=root / "run").root


def test_evaluate_prints_only_its_table(rsl_rl_run: Path) -> None:
    result = CliRunner().invoke(app, ["evaluate", str(rsl_rl_run)])
    assert result.exit_code == 0, f"{result.exception!r}\n{result.output}"
    out = " ".join(result.stdout.split())  # the table's title wraps at its width
    for chatter in RSL_RL_CHATTER:
        assert chatter not in out, out
    # The table comes first. Its title wraps at the terminal width, possibly inside the (long) run path.
    assert "".join(out.split()).startswith("".join(f"{rsl_rl_run}: 2 deterministic episodes".split())), out
    assert "return_vanilla" in out
    log = rsl_rl_run / "eval" / "eval.log"
    assert f"rsl-rl's messages: {log}" in out
    text = log.read_text()
    assert "== bfc evaluate: final/model.pt, 2 episode(s), seed 10000" in text
    for chatter in RSL_RL_CHATTER:
        assert chatter in text


def test_a_second_evaluation_appends_to_the_log(rsl_rl_run: Path) -> None:
    log = rsl_rl_run / "eval" / "eval.log"
    before = log.read_text().count("== bfc evaluate") if log.is_file() else 0
    result = CliRunner().invoke(app, ["evaluate", str(rsl_rl_run), "--episodes", "1", "--seed", "3"])
    assert result.exit_code == 0, result.output
    text = log.read_text()
    assert text.count("== bfc evaluate") == before + 1
    assert "1 episode(s), seed 3" in text


def test_evaluation_runs_on_one_torch_thread_whatever_the_callers_count(
    rsl_rl_run: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A forward pass sums in another order on more threads, and a rollout carries that last bit into another
    # trajectory: bfc evaluate must give what the compare (and training, one thread) gave on the same machine.
    import torch

    import bfc.evaluate.batched as batched
    from bfc.evaluate.evaluate import evaluate_run

    seen = []
    real = batched.evaluate_batched

    def spy(*args, **kwargs):  # passes through
        seen.append(torch.get_num_threads())
        return real(*args, **kwargs)

    monkeypatch.setattr(batched, "evaluate_batched", spy)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        first = evaluate_run(rsl_rl_run, episodes=2)
        assert seen == [1] and torch.get_num_threads() == 2  # restored for the caller
    finally:
        torch.set_num_threads(before)
    assert evaluate_run(rsl_rl_run, episodes=2)["per_episode"] == first["per_episode"]
