"""benchmarks/go1_joint_margins.py on a committed jump run: it replays bfc evaluate's tracking protocol exactly,
and shows what results/go1/jump/joint-margins.md says (vanilla holds 0.38 m on knees past the bound)."""

from __future__ import annotations

import json

import pytest

from tests.benchmarks.helpers import REPO, load_benchmark

RUN = REPO / "results" / "go1" / "jump" / "vanilla" / "seed_1"


def _module():
    return load_benchmark("go1_joint_margins")


@pytest.mark.skipif(not (RUN / "final" / "model.pt").is_file(), reason="the committed jump run is not here")
def test_it_replays_the_tracking_protocol_of_bfc_evaluate() -> None:
    protocol, names, positions, energy = _module().joint_positions(RUN)
    rows = json.loads((RUN / "eval" / "summary.json").read_text(encoding="utf-8"))["tracking"]["rows"]
    assert [list(c) for c in protocol.commands] == [row["command"] for row in rows]
    assert energy.tolist() == pytest.approx([row["energy_abs_per_step"] for row in rows], rel=1e-3)
    assert positions.shape == (len(rows), 500, 12) and len(names) == 12  # 10 s at 50 Hz, the 12 joints
    tall = protocol.commands.index((0.38, 0.0, 0.0))
    calves = [j for j, name in enumerate(names) if "calf" in name]
    assert positions[tall, :, calves].mean(dim=0).max() > 1.0  # a knee held past the upper bound
    assert float((positions[tall] > 1).any(dim=1).float().mean()) == pytest.approx(rows[tall]["violation_fraction"])
