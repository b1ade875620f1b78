"""``deploy_go1``: what the CLI calls (`bfc deploy go1 BUNDLE --backend ...`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from bfc.deploy.go1 import DeployReport, deploy_go1, resolve_bundle
from bfc.errors import BfcError


def test_deploy_sim_report_and_default_log(bundle: Path, tiny_run: Path) -> None:
    lines: list[str] = []
    report = deploy_go1(tiny_run, "sim", duration_s=3.0, command=(0.5, 0.0, 0.0), echo=lines.append)
    assert isinstance(report, DeployReport) and report.backend == "sim"
    assert report.log_path == bundle / "logs" / "deploy-sim.npz" and report.log_path.is_file()
    assert report.steps == report.ramp_steps + report.policy_steps + report.damping_steps
    assert report.ramp_steps == 100 and report.end_reason in {"duration", "trip"}
    assert report.trip_reason == (None if report.trip is None else report.trip.reason.value)
    assert not report.timing.realtime and report.timing.periods > 0
    assert report.summary["steps"] == report.steps and "energy_abs_J" in report.summary
    text = "\n".join(report.lines())
    assert "backend sim" in text and "timing:" in text and "log:" in text


def test_deploy_torchscript_runtime_and_replay_of_a_log(bundle: Path, tmp_path: Path) -> None:
    first = deploy_go1(bundle, "sim", duration_s=2.4, runtime="torchscript", log_path=tmp_path / "a.jsonl")
    assert first.log_path == tmp_path / "a.jsonl"
    again = deploy_go1(bundle, "replay", duration_s=1.0, states=tmp_path / "a.jsonl", log_path=tmp_path / "b.npz")
    assert again.backend == "replay" and again.steps > 0


def test_deploy_unitree_needs_confirmation(bundle: Path) -> None:
    with pytest.raises(BfcError, match="without confirmation"):
        deploy_go1(bundle, "unitree", duration_s=1.0, target_ip="127.0.0.1")


def test_bad_backend_and_bundle(bundle: Path, tmp_path: Path) -> None:
    with pytest.raises(BfcError, match="unknown deploy backend"):
        deploy_go1(bundle, "gazebo")
    with pytest.raises(BfcError, match="no deploy bundle"):
        resolve_bundle(tmp_path)
    assert resolve_bundle(bundle / "manifest.json") == bundle
