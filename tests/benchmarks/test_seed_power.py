"""benchmarks/seed_power.py: how often more seeds would give a CI that excludes 1, on hand-made per-seed numbers."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.benchmarks.helpers import REPO, load_benchmark


def _summary(tmp_path: Path, per_seed: dict[str, list[float]]) -> Path:
    pooled = {v: {"per_seed": {str(k): x for k, x in enumerate(values)}} for v, values in per_seed.items()}
    (tmp_path / "summary.json").write_text(json.dumps({"paper": {"pooled_actuation": pooled}}), encoding="utf-8")
    return tmp_path


def test_a_clear_effect_is_found_and_no_effect_is_not(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # vanilla ~100 +- 1; "clear" at half of it; "none" at vanilla's own numbers; "worse" at twice.
    vanilla = [99.0, 100.0, 101.0, 100.5, 99.5]
    cmp = _summary(tmp_path, {"vanilla": vanilla, "clear": [x / 2 for x in vanilla], "none": vanilla,
                              "worse": [x * 2 for x in vanilla]})  # fmt: skip
    module = load_benchmark("seed_power")
    rows = {r["variant"]: r for r in module.power(module.per_seed_coefficients(json.loads(
        (cmp / "summary.json").read_text())), [10], 200, np.random.default_rng(0))}  # fmt: skip
    assert rows["clear"]["ratio_of_means"] == pytest.approx(0.5)
    assert rows["clear"]["by_seeds"][10] == {"below": 1.0, "above": 0.0}
    assert rows["worse"]["by_seeds"][10] == {"below": 0.0, "above": 1.0}
    assert rows["none"]["by_seeds"][10]["below"] < 0.2 and rows["none"]["by_seeds"][10]["above"] < 0.2
    assert module.main([str(cmp), "--seeds", "10", "--futures", "50"]) == 0
    out = capsys.readouterr().out
    assert "| clear | 5 (5) | 0.50 | 1.00 / 0.00 |" in out


def test_the_ci_of_a_future_is_the_bootstrap_of_the_ratio_of_means() -> None:
    module = load_benchmark("seed_power")
    arm, ref = np.array([[1.0, 1.0, 1.0]]), np.array([[2.0, 2.0]])  # no spread: every resample gives 0.5
    assert module.ratio_ci(arm, ref, np.random.default_rng(0)).tolist() == [[0.5, 0.5]]
    grown = module.grow(np.array([1.0, 3.0]), 4, futures=3, rng=np.random.default_rng(0))
    assert grown.shape == (3, 4) and (grown[:, :2] == [1.0, 3.0]).all()  # the runs so far are kept


def test_a_summary_without_per_seed_numbers_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    (tmp_path / "summary.json").write_text(json.dumps({"paper": {}}), encoding="utf-8")
    module = load_benchmark("seed_power")
    assert module.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path / "summary.json") in err and "bfc report" in err and "\n" not in err.strip()
    assert module.main([str(tmp_path / "absent")]) == 2
    assert module.main([str(tmp_path), "--seeds", "1"]) == 2


def test_it_reads_a_committed_comparison() -> None:
    directory = REPO / "results" / "halfcheetah-td3-150k"
    summary = json.loads((directory / "summary.json").read_text(encoding="utf-8"))
    coefficients = load_benchmark("seed_power").per_seed_coefficients(summary)
    assert {k: v.size for k, v in coefficients.items()} == {"vanilla": 5, "quadratic": 5, "exponential": 5}
