"""benchmarks/go1_deploy_seeds.py on the committed deploy summaries: a seed already deployed is not deployed
again, and the table and the choice redrawn from the kept summaries are the committed ones."""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path

import pytest

from tests.benchmarks.helpers import REPO, load_benchmark

SEEDS = REPO / "results" / "go1" / "deploy-sim" / "seeds"


def _module():
    return load_benchmark("go1_deploy_seeds")


@pytest.fixture()
def dirs(tmp_path: Path) -> tuple[Path, Path]:
    """(a compare directory with an empty final policy for every committed seed, a copy of the committed OUT)."""
    if not (SEEDS / "seeds.md").is_file():
        pytest.skip("results/go1/deploy-sim/seeds is not in this checkout")
    out = tmp_path / "seeds"
    shutil.copytree(SEEDS, out)
    compare = tmp_path / "compare"
    for summary in SEEDS.glob("*/seed_*/vx0.5/summary.json"):
        seed_dir = summary.parents[1]
        final = compare / seed_dir.parent.name / seed_dir.name / "final" / "model.pt"
        final.parent.mkdir(parents=True)
        final.touch()
        os.utime(final, (0, 0))  # trained long before its deploy
    return compare, out


def _main(module, monkeypatch: pytest.MonkeyPatch, *args: str) -> list[str]:
    """Run the benchmark's main with a fake deploy that returns the committed summaries; the seeds it deployed."""
    deployed = []

    def fake_deploy(run: Path, out: Path, scratch: Path) -> dict[float, dict]:
        deployed.append(f"{run.parent.name}/{run.name}")
        committed = SEEDS / run.parent.name / run.name
        return {c: json.loads((committed / f"vx{c}" / "summary.json").read_text()) for c in module.COMMANDS}

    monkeypatch.setattr(module, "deploy_seed", fake_deploy)
    monkeypatch.setattr(sys, "argv", ["go1_deploy_seeds.py", *args])
    module.main()
    return deployed


def test_seeds_already_deployed_are_kept_and_redraw_the_committed_table(
    dirs: tuple[Path, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    compare, out = dirs
    module = _module()
    (out / "vanilla" / "seed_3" / "vx1.0" / "summary.json").unlink()  # one command missing: that seed is redone
    (compare / "exponential" / "seed_2" / "final" / "model.pt").touch()  # trained again after its deploy: redone
    assert _main(module, monkeypatch, str(compare), str(out)) == ["exponential/seed_2", "vanilla/seed_3"]
    assert (out / "seeds.md").read_text() == (SEEDS / "seeds.md").read_text()
    assert json.loads((out / "choice.json").read_text()) == json.loads((SEEDS / "choice.json").read_text())


def test_redeploy_deploys_every_seed(dirs: tuple[Path, Path], monkeypatch: pytest.MonkeyPatch) -> None:
    compare, out = dirs
    deployed = _main(_module(), monkeypatch, str(compare), str(out), "--redeploy")
    assert sorted(deployed) == sorted(f"{p.parent.name}/{p.name}" for p in compare.glob("*/seed_*"))
    assert len(deployed) >= 8  # vanilla and exponential, seeds 0-3 at least
