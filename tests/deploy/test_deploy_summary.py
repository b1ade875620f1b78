"""``bfc deploy go1 ... --log DIR`` writes a tracking summary; commands outside the training range are refused."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from bfc.deploy.go1 import deploy_go1
from bfc.deploy.log import _tracking
from bfc.deploy.manifest import Manifest
from bfc.errors import BfcError


def test_log_directory_gets_the_log_and_a_summary(bundle: Path, tmp_path: Path) -> None:
    out = tmp_path / "deploy"
    report = deploy_go1(bundle, "sim", duration_s=2.5, command=(0.5, 0.0, 0.0), log_path=out, echo=lambda _: None)
    summary = json.loads((out / "summary.json").read_text())
    assert (out / "log.npz").is_file()
    for key in ("mean_forward_velocity", "tracking_error", "tracking_error_vx", "energy_per_step", "duration_s"):
        assert np.isfinite(summary[key]), key
    assert summary["trip"] is None and report.trip is None
    assert summary["command"] == [0.5, 0.0, 0.0]
    assert summary["energy_per_step"] == pytest.approx(summary["log"]["energy_abs_J"] / summary["log"]["policy_steps"])
    log = summary["log"]
    assert log["min_base_height"] <= log["mean_base_height"] < 0.5  # the trunk's posture over the policy phase
    # Standing still against a 0.5 m/s command: the error is about the command itself.
    assert summary["tracking_error_vx"] == pytest.approx(abs(summary["mean_forward_velocity"] - 0.5), abs=0.2)


def test_tracking_is_measured_in_the_body_frame() -> None:
    yaw = np.pi / 2  # facing +y: a world-frame +y velocity is forward
    quat = np.tile([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)], (4, 1))
    cols = {"quat": quat, "gt_base_vx": np.zeros(4), "gt_base_vy": np.full(4, 0.4)}
    out = _tracking(cols, {"command": [0.5, 0.0, 0.0]}, np.ones(4, dtype=bool))
    assert out["mean_forward_velocity"] == pytest.approx(0.4)
    assert out["tracking_error"] == pytest.approx(0.1) and out["tracking_error_vx"] == pytest.approx(0.1)


def test_command_outside_the_training_range_is_refused_unless_allowed(bundle: Path, tmp_path: Path) -> None:
    ranges = Manifest.load(bundle).command_ranges
    assert ranges is not None
    too_fast = ranges[0][1] + 1.0
    with pytest.raises(BfcError) as info:
        deploy_go1(bundle, "sim", duration_s=0.3, command=(too_fast, 0.0, 0.0), log_path=tmp_path / "a.npz")
    assert info.value.field == "--command" and "--allow-outside-training-range" in (info.value.fix or "")
    assert not (tmp_path / "a.npz").exists()
    lines: list[str] = []
    deploy_go1(bundle, "sim", duration_s=0.3, command=(too_fast, 0.0, 0.0), log_path=tmp_path / "b.npz",
               allow_outside_training_range=True, echo=lines.append)  # fmt: skip
    assert any("outside the training range" in line for line in lines)


def test_a_format_2_bundle_has_no_range_and_says_so(bundle: Path, tmp_path: Path) -> None:
    copy = tmp_path / "bundle"
    shutil.copytree(bundle, copy)
    data = json.loads((copy / "manifest.json").read_text())
    assert data["command_ranges"] is not None  # format 3 writes them
    lines: list[str] = []
    manifest = Manifest.model_validate({**data, "command_ranges": None})
    from bfc.deploy.go1 import check_command

    check_command(manifest, (5.0, 0.0, 0.0), False, lines.append)
    assert lines and "not checked" in lines[0]
