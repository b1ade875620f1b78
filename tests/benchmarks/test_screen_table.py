"""benchmarks/screen_table.py on the committed HalfCheetah screen: one row per point, vanilla as reference."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.benchmarks.helpers import REPO, load_benchmark

SCREEN = REPO / "results" / "halfcheetah-screen"


def _module():
    return load_benchmark("screen_table")


@pytest.fixture()
def screen(tmp_path: Path) -> Path:
    if not (SCREEN / "vanilla").is_dir():
        pytest.skip("results/halfcheetah-screen/vanilla is not in this checkout")
    out = tmp_path / "screen"
    shutil.copytree(SCREEN, out, ignore=shutil.ignore_patterns("final", "tb", "checkpoints", "*.png"))
    return out


def _seed_returns(screen: Path, point: str) -> list[float]:
    return [
        json.loads(p.read_text())["mean"]["return_vanilla"]
        for p in sorted((screen / point).glob("seed_*/eval/summary.json"))
    ]


def test_every_point_gets_a_row_against_vanilla(screen: Path) -> None:
    module = _module()
    assert module.main([str(screen)]) == 0
    written = json.loads((screen / "screen.json").read_text())
    rows = {row["point"]: row for row in written["rows"]}
    vanilla = rows["vanilla/vanilla"]
    assert vanilla["kernel"] == "vanilla" and vanilla["relative_return"] == 1.0
    assert vanilla["relative_actuation"] == pytest.approx(1.0)
    returns = _seed_returns(screen, "vanilla/vanilla")
    assert vanilla["return_mean"] == pytest.approx(np.mean(returns))
    assert vanilla["return_std"] == pytest.approx(np.std(returns, ddof=1))
    shaped = [row for row in rows.values() if row["kernel"] != "vanilla"]
    assert shaped and all(row["hdot"] in {"analytic", "difference"} for row in shaped)
    auto = rows["auto/points/weight=auto,hdot=difference"]
    assert auto["weight"].startswith("auto (") and auto["relative_return"] == pytest.approx(
        auto["return_mean"] / vanilla["return_mean"]
    )
    best = max((r for r in shaped if r["kernel"] == "exponential"), key=lambda r: r["return_mean"])
    assert written["picks"]["exponential"] == best["point"]
    table = (screen / "screen.md").read_text()
    assert table.count("\n| `") == len(rows) and "**(pick)**" in table


def test_a_point_with_one_seed_is_shown_but_not_picked(screen: Path) -> None:
    module = _module()
    for seed_dir in sorted(screen.glob("*/points/*/seed_1")):
        shutil.rmtree(seed_dir)
    rows = module.screen_rows(module.find_runs(screen))
    assert any(row["kernel"] != "vanilla" and row["seeds"] == [0] for row in rows)
    assert module.picks(rows) == {}


def test_a_screen_without_runs_is_refused(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="no evaluated run"):
        _module().main([str(tmp_path)])


def test_the_table_shows_b_and_the_barrier_return(screen: Path) -> None:
    module = _module()
    rows = {row["point"]: row for row in module.screen_rows(module.find_runs(screen))}
    point = "exponential-a0.01/points/delta.a=0.01,hdot=difference,weight=1"
    assert rows[point]["b"] == 10.0 and rows["quadratic/points/delta.a=0.03,hdot=difference,weight=1"]["b"] == ""
    barrier = [json.loads(p.read_text())["mean"]["return_barrier"]
               for p in sorted((screen / point).glob("seed_*/eval/summary.json"))]  # fmt: skip
    assert rows[point]["return_barrier"] == pytest.approx(np.mean(barrier))
    assert np.isnan(rows["vanilla/vanilla"]["return_barrier"])
    # The committed screen's evals predate barrier_share: none, not a zero; a run that has it is averaged.
    assert np.isnan(rows[point]["barrier_share"])
    for k, path in enumerate(sorted((screen / point).glob("seed_*/eval/summary.json"))):
        summary = json.loads(path.read_text())
        path.write_text(json.dumps(summary | {"mean": summary["mean"] | {"barrier_share": 0.02 * (k + 1)}}))
    rows = {row["point"]: row for row in module.screen_rows(module.find_runs(screen))}
    assert rows[point]["barrier_share"] == pytest.approx(0.03)
    table = module.markdown(screen, list(rows.values()), {})
    assert "| barrier return | barrier share |" in table and "| 0.03 |" in table
