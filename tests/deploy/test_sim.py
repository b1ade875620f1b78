"""Sim-to-sim: the bundle in the MuJoCo sim backend (500 Hz physics, PD in Python, its own observation path)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bfc.deploy.backends.sim import SimBackend, SimNoise
from bfc.deploy.log import load_log, summarise_log
from bfc.deploy.loop import ControlLoop
from bfc.deploy.manifest import Manifest
from bfc.deploy.policy import load_policy
from tests.deploy.helpers import STALL_PROOF_WATCHDOG, ConstantPolicy


def test_sim_runs_at_500_hz(manifest: Manifest) -> None:
    sim = SimBackend(manifest)
    assert sim.model.opt.timestep == 0.002 and sim.substeps == 10  # not the training env's 0.005
    assert sim.robot.joint_names == manifest.motor_order and manifest.check_against(sim.robot) == []
    sim.start()
    t0 = sim.read_state().timestamp
    sim.advance(0.02)
    assert sim.read_state().timestamp == pytest.approx(t0 + 0.02) and sim.physics_steps == 10


def test_zero_policy_stands_10_s_without_a_trip(manifest: Manifest, tmp_path: Path) -> None:
    """Lying -> 2 s ramp -> 8 s of zero actions (PD holds the default pose): no trip, the robot stands."""
    path = tmp_path / "zero.npz"
    result = ControlLoop(manifest, ConstantPolicy(), SimBackend(manifest), duration_s=10.0, realtime=False,
                         log_path=path).run()  # fmt: skip
    assert result.trip is None and result.end_reason == "duration"
    assert (result.ramp_steps, result.policy_steps) == (100, 400)
    cols, _ = load_log(path)
    policy = cols["phase"] == 1
    z = cols["gt_base_z"][policy]
    assert z.min() > 0.25 and abs(cols["gt_base_x"][policy][-1]) < 0.1  # standing, in place
    assert cols["gt_base_z"][0] < 0.15  # it started lying down
    s = summarise_log(path)
    assert s["max_tilt_rad"] < 0.2 and s["violation_fraction"] == 0.0


def test_exported_tiny_policy_10_s(bundle: Path, manifest: Manifest, tmp_path: Path) -> None:
    """The sim-to-sim check of the issue: a policy exported from a short training runs 10 s without a trip.

    Trained for 192 steps, its actions stay small, so the PD holds the robot near the default pose; a trip
    here means the observation layout, joint order or action scaling is wrong in the loop.
    """
    path = tmp_path / "tiny.npz"
    loop = ControlLoop(manifest, load_policy(bundle, "onnx"), SimBackend(manifest), duration_s=10.0,
                       realtime=False, log_path=path)  # fmt: skip
    result = loop.run()
    assert result.trip is None and result.end_reason == "duration", result.trip
    s = summarise_log(path)
    assert s["steps"] == result.steps > 100 and s["policy_steps"] == result.policy_steps
    assert np.isfinite(s["energy_abs_J"]) and np.isfinite(s["action_change"])
    print(f"tiny policy in sim: {result.end_reason}, trip {result.trip}, summary {s}")


def test_realtime_sim_in_its_own_thread(manifest: Manifest) -> None:
    sim = SimBackend(manifest, realtime=True, init_pose="default")
    # No upper bound on a period: a loaded machine may stall a real-clock run for 100 ms (tests/deploy/test_loop.py
    # times the pacing exactly, on a virtual clock).
    result = ControlLoop(manifest, ConstantPolicy(), sim, duration_s=1.0, ramp_s=0.2, damp_s=0.1,
                         safety=STALL_PROOF_WATCHDOG, realtime=True).run()  # fmt: skip
    assert result.trip is None and result.end_reason == "duration"
    assert result.timing.periods == 49 and result.timing.period_mean >= 0.0195  # paced: deadlines never come early
    assert 250 <= sim.physics_steps <= 700  # about 500 Hz for about 1.1 s; a starved thread drops steps, never adds
    assert sim._thread is None  # stopped


def test_noise_and_latency(manifest: Manifest) -> None:
    sim = SimBackend(manifest, noise=SimNoise(q=0.01, qd=0.1, gyro=0.05, quat=0.01), latency_periods=2)
    assert sim.latency_steps == 20
    sim.start()
    for _ in range(5):
        sim.advance(0.02)
    state = sim.read_state()
    assert state.timestamp == pytest.approx(sim.data.time - 0.04)  # two periods old
    assert abs(np.linalg.norm(state.quat) - 1.0) < 1e-9
    clean = SimBackend(manifest, latency_periods=2)
    clean.start()
    for _ in range(5):
        clean.advance(0.02)
    assert not np.allclose(state.q, clean.read_state().q) and np.allclose(state.q, clean.read_state().q, atol=0.1)
    result = ControlLoop(manifest, ConstantPolicy(), SimBackend(manifest, noise={"q": 0.005}, latency_periods=1),
                         duration_s=4.0, realtime=False).run()  # fmt: skip
    assert result.trip is None
