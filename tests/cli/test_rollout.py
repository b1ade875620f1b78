"""``bfc rollout``: the reward parts next to the task reward, each ``dh/dt`` mode's telescoping error, a warning."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner, Result

from bfc.cli import app
from bfc.inject.rollout import diagnose

REPO = Path(__file__).resolve().parents[2]
CHEETAH = REPO / "specs" / "walkers" / "halfcheetah-exp.yaml"
ROWS = ("task reward", "gamma * h", "dh/dt term", "barrier total")
MODES = ("analytic", "finite_difference", "difference")

UserError = Callable[[Result], str]


def rollout(runner: CliRunner, spec: Path, *args: str) -> Result:
    return runner.invoke(app, ["rollout", str(spec), *args])


def telescoping_rows(output: str) -> dict[tuple[str, str], float]:
    """``(actions, mode) -> error`` from the telescoping table."""
    rows = {}
    for line in output.splitlines():
        cells = [c.strip() for c in line.split("│")[1:-1]]
        if len(cells) == 5 and cells[1] in MODES:
            rows[cells[0], cells[1]] = float(cells[4])
    return rows


def cheetah_with(tmp_path: Path, name: str, **barrier: object) -> Path:
    """The bundled HalfCheetah spec with its barrier's fields ``barrier`` replaced, written as ``name``.yaml."""
    data = yaml.safe_load(CHEETAH.read_text())
    data["barriers"][0] |= barrier
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def auto_spec(tmp_path: Path, target: float = 0.1) -> Path:
    calibration = {"target": target, "steps": 300, "seed": 0}
    return cheetah_with(tmp_path, "cheetah-auto", weight="auto", calibration=calibration)


def heavy_spec(tmp_path: Path) -> Path:
    """The HalfCheetah spec at a = 0.1, ten times its screened a: a barrier that outweighs the task reward."""
    delta = yaml.safe_load(CHEETAH.read_text())["barriers"][0]["delta"]
    return cheetah_with(tmp_path, "cheetah-heavy", delta=delta | {"a": 0.1})


def test_rollout_prints_parts_modes_and_a_warning(runner: CliRunner, tmp_path: Path) -> None:
    result = rollout(runner, heavy_spec(tmp_path), "--steps", "300")
    assert result.exit_code == 0, result.output
    out = result.output
    for row in ROWS:
        assert row in out, row
    for column in ("random: mean", "random: mean |.|", "zero: mean", "zero: mean |.|"):
        assert column in out
    assert "random actions: 300 steps" in out and "zero actions: 300 steps" in out
    errors = telescoping_rows(out)
    assert set(errors) == {(a, m) for a in ("random", "zero") for m in MODES}
    for actions in ("random", "zero"):
        assert abs(errors[actions, "difference"]) < 1e-9  # difference telescopes exactly
    assert abs(errors["random", "analytic"]) > 1e-3 and abs(errors["random", "finite_difference"]) > 1e-3
    text = " ".join(out.split())
    assert "WARNING: under random actions the barrier's mean |r_BF|" in text
    assert "exceeds the task reward's" in text


def test_rollout_seed_and_steps_are_honoured(runner: CliRunner) -> None:
    first = rollout(runner, CHEETAH, "--steps", "40", "--seed", "5")
    second = rollout(runner, CHEETAH, "--steps", "40", "--seed", "5")
    assert first.exit_code == second.exit_code == 0, first.output
    assert "(seed 5)" in first.output and "random actions: 40 steps" in first.output
    assert first.output == second.output


def test_auto_weight_prints_no_warning_under_random_actions(runner: CliRunner, tmp_path: Path) -> None:
    spec = auto_spec(tmp_path)
    result = rollout(runner, spec, "--steps", "300")
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "under random actions the barrier" not in text
    for row in ROWS:
        assert row in result.output
    # Same steps and seed as the calibration probe: the barrier is exactly target times the task reward.
    random, _ = diagnose(spec, steps=300, seed=0)
    assert random.actions == "random"
    assert random.parts["barrier"].mean_abs / random.parts["task"].mean_abs == pytest.approx(0.1, rel=1e-6)
    assert not random.barrier_dominates


def test_rollout_of_a_difference_spec_reports_no_analytic_row(runner: CliRunner, tmp_path: Path) -> None:
    spec = tmp_path / "cartpole.yaml"
    spec.write_text(
        "env: CartPole-v1\nbarriers:\n  - {name: pole, type: quadratic, indices: [2], bounds: [[-0.2095, 0.2095]],"
        " delta: {a: 1.0}, hdot: difference}\n"
    )
    result = rollout(runner, spec, "--steps", "100")
    assert result.exit_code == 0, result.output
    errors = telescoping_rows(result.output)
    assert {m for _, m in errors} == {"finite_difference", "difference"}  # no observed rates: no analytic
    assert abs(errors["random", "difference"]) < 1e-9
    assert "episode(s)" in result.output


def test_rollout_of_a_missing_spec_is_a_user_error(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    message = user_error(rollout(runner, tmp_path / "nowhere.yaml"))
    assert "nowhere.yaml" in message and "not found" in message


def test_rollout_of_an_invalid_spec_is_a_user_error(runner: CliRunner, tmp_path: Path, user_error: UserError) -> None:
    spec = tmp_path / "bad.yaml"
    spec.write_text(
        "env: CartPole-v1\nbarriers:\n  - {name: pole, type: quadratic, indices: [2], bounds: [[-0.2, 0.2]],"
        " delta: {a: 1.0}, hdot: difference, weight: 1.0, calibration: {target: 0.1}}\n"
    )
    message = user_error(rollout(runner, spec))
    assert "barriers.0.calibration" in message


def test_rollout_says_per_entry_how_often_and_how_far_the_probe_was_outside(runner: CliRunner) -> None:
    import numpy as np

    from bfc.compiler import compile_spec
    from bfc.compiler.probe import record_trajectory

    compiled = compile_spec(CHEETAH)
    (random,) = diagnose(compiled, steps=300, seed=0, actions=("random",))
    (barrier,) = compiled.resolved.barriers
    obs = record_trajectory(compiled.resolved.env, 300, 0, "random").obs
    assert list(random.by_entry) == [f"{barrier.name}/{e.name}" for e in barrier.entries]
    any_outside = np.zeros(len(obs), dtype=bool)
    for entry in barrier.entries:  # the cheetah observes its joint angles as they are: no scale or offset
        s = obs[:, entry.obs_index]
        excess = np.maximum(0.0, np.maximum(s - entry.upper, entry.lower - s))
        got = random.by_entry[f"{barrier.name}/{entry.name}"]
        assert got.outside == pytest.approx(np.mean(excess > 0))
        assert got.largest == pytest.approx(excess.max())
        assert got.mean_outside == pytest.approx(excess[excess > 0].mean() if (excess > 0).any() else 0.0)
        any_outside |= excess > 0
    assert random.steps_outside == int(any_outside.sum()) > 0  # random actions take a cheetah past its limits

    result = rollout(runner, CHEETAH, "--steps", "300")
    assert result.exit_code == 0, result.output
    assert "bounds per entry: share of steps outside" in result.output
    first = barrier.entries[0]
    row = next(line for line in result.output.splitlines() if f"{barrier.name}/{first.name} " in line)
    assert f"{random.by_entry[f'{barrier.name}/{first.name}'].outside:.1%}" in row
