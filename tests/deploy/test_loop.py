"""The control loop: start-up ramp, observation inputs, logging and metrics, timing, order of events."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bfc.deploy.backends.base import CommandWatchdog
from bfc.deploy.backends.replay import ReplayBackend, standing_states
from bfc.deploy.backends.sim import SimBackend
from bfc.deploy.log import load_log, summarise_log
from bfc.deploy.loop import ControlLoop, Ramp
from bfc.deploy.manifest import Manifest
from bfc.errors import BfcError
from tests.deploy.helpers import STALL_PROOF_WATCHDOG, ConstantPolicy, VirtualTime


def _lying(manifest: Manifest) -> np.ndarray:
    return np.array([0.0, 1.15, -2.8] * 4)


def test_ramp_is_interpolated_and_capped(manifest: Manifest) -> None:
    start = _lying(manifest)
    default = manifest.array("default_pose")
    backend = ReplayBackend(standing_states(300, start))  # the robot never moves: pure command check
    loop = ControlLoop(
        manifest, ConstantPolicy(), backend, duration_s=2.5, ramp_s=2.0, ramp_max_step=0.05, realtime=False
    )
    result = loop.run()
    assert result.ramp_steps == 100 and result.policy_steps == 25 and result.trip is None
    targets = np.array([c.targets for c in backend.commands if c.kind == "position"])
    ramp = targets[:100]
    steps = np.diff(np.vstack([start, ramp]), axis=0)
    assert np.abs(steps).max() <= 0.05 + 1e-12  # capped
    expected = start + np.outer(np.arange(1, 101) / 100, default - start)  # linear (nothing here hits the cap)
    np.testing.assert_allclose(ramp, expected, atol=1e-12)
    np.testing.assert_allclose(ramp[-1], default)  # hand-over at the default pose
    np.testing.assert_allclose(targets[100:], np.broadcast_to(default, (25, 12)))  # zero actions after


def test_ramp_cap_stretches_a_long_ramp() -> None:
    ramp = Ramp(np.zeros(1), np.array([1.0]), steps=2, max_step=0.3)
    out = [float(ramp.next()[0]) for _ in range(4)]
    assert out == pytest.approx([0.3, 0.6, 0.9, 1.0]) and ramp.done


def test_observation_inputs_command_and_last_action(manifest: Manifest) -> None:
    action = np.linspace(-1.0, 1.0, 12)
    policy = ConstantPolicy(action)
    backend = ReplayBackend(standing_states(100, manifest.array("default_pose")))
    ControlLoop(manifest, policy, backend, command=(0.7, -0.2, 0.3), duration_s=0.5, ramp_s=0.1,
                realtime=False).run()  # fmt: skip
    first, second = policy.seen[1], policy.seen[2]  # seen[0] is the pre-flight probe
    np.testing.assert_allclose(first[6:9], [0.7, -0.2, 0.3], atol=1e-7)
    np.testing.assert_allclose(first[33:45], 0.0)  # no action before the first policy step
    np.testing.assert_allclose(second[33:45], action, atol=1e-7)  # the previous (clipped) action
    np.testing.assert_allclose(first[3:6], [0.0, 0.0, -1.0])
    np.testing.assert_allclose(first[9:21], 0.0, atol=1e-7)  # at the default pose
    sent = backend.commands[5].targets
    np.testing.assert_allclose(sent, manifest.array("default_pose") + manifest.array("action_scale") * action)


def test_actions_are_clipped_like_the_env(manifest: Manifest) -> None:
    policy = ConstantPolicy(500.0)  # beyond clip_actions = 100
    backend = ReplayBackend(standing_states(100, manifest.array("default_pose")))
    result = ControlLoop(manifest, policy, backend, duration_s=0.3, ramp_s=0.1, realtime=False).run()
    policy_rows = [r for r in result.rows if r["phase"] == 1]
    np.testing.assert_allclose(policy_rows[0]["action"], 100.0)
    np.testing.assert_allclose(policy.seen[2][33:45], 100.0)


@pytest.mark.parametrize("suffix", [".npz", ".jsonl"])
def test_log_and_summary(manifest: Manifest, tmp_path: Path, suffix: str) -> None:
    q = manifest.array("default_pose")
    states = standing_states(100, q, tau=np.full(12, 2.0), qd=np.full(12, 0.5))  # 12 W, constant
    actions = iter([np.zeros(12)] + [np.full(12, 0.2 * (i % 2)) for i in range(200)])  # probe, then 0, .2, 0, ...

    class Alternating(ConstantPolicy):
        def __call__(self, obs: np.ndarray) -> np.ndarray:
            return next(actions).astype(np.float32)

    path = tmp_path / f"log{suffix}"
    result = ControlLoop(manifest, Alternating(), ReplayBackend(states), duration_s=1.0, ramp_s=0.2,
                         damp_s=0.1, realtime=False, log_path=path).run()  # fmt: skip
    assert result.log_path == path and path.is_file()
    cols, meta = load_log(path)
    assert cols["q"].shape == (55, 12) and cols["obs"].shape == (55, 45) and cols["h"].shape == (55,)
    assert list(np.unique(cols["phase"])) == [0, 1, 2]
    assert meta["trip"] is None and meta["end_reason"] == "duration" and meta["dt"] == 0.02
    s = summarise_log(path)
    assert (s["steps"], s["ramp_steps"], s["policy_steps"], s["damping_steps"]) == (55, 10, 40, 5)
    assert s["energy_J"] == pytest.approx(0.02 * 12 * 1.0 * 40)  # dt * sum_j tau qd over policy steps
    assert s["energy_abs_J"] == pytest.approx(s["energy_J"])
    assert s["mean_power_W"] == pytest.approx(12.0)
    assert s["action_change"] == pytest.approx(0.2, rel=1e-6)  # every step changes every entry by 0.2
    assert s["violation_fraction"] == 0.0 and s["max_excess"] == 0.0
    assert s["min_h"] > 0 and s["trip"] is None
    if suffix == ".jsonl":
        first = json.loads(path.read_text().splitlines()[0])
        assert first["meta"]["env_id"] == "bfc/Go1-Velocity"  # streamed: the meta line comes first


def test_violations_in_the_summary(manifest: Manifest, tmp_path: Path) -> None:
    from bfc.deploy.safety import SafetyMonitor

    mon = SafetyMonitor(manifest)
    q = manifest.array("default_pose").copy()
    q[7] = mon.upper[7] + 0.04
    states = standing_states(20, manifest.array("default_pose")) + standing_states(80, q)[20:]
    path = tmp_path / "v.npz"
    ControlLoop(manifest, ConstantPolicy(), ReplayBackend(states), duration_s=1.0, ramp_s=0.2, realtime=False,
                log_path=path).run()  # fmt: skip
    s = summarise_log(path)
    # read 0 arms the monitor, reads 1-10 ramp, reads 11-50 are the 40 policy steps; 20-50 are outside
    assert s["violation_fraction"] == pytest.approx(31 / 40) and s["max_excess"] == pytest.approx(0.04)


class ComputingPolicy(ConstantPolicy):
    """Takes ``compute_s`` of virtual time a call, and ``stall_s`` on call number ``stall_call`` (0-based)."""

    def __init__(self, time: VirtualTime, compute_s: float, stall_call: int, stall_s: float) -> None:
        super().__init__()
        self.time, self.compute_s, self.stall_call, self.stall_s = time, compute_s, stall_call, stall_s

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        self.time.now += self.stall_s if self.calls == self.stall_call else self.compute_s
        return super().__call__(obs)


def test_realtime_timing_statistics_count_an_overrun_and_restart_the_schedule(manifest: Manifest) -> None:
    time = VirtualTime()
    backend = ReplayBackend(standing_states(100, manifest.array("default_pose")))
    backend.watchdog = CommandWatchdog(clock=time.clock)  # the loop sets its timeout: 5 periods of virtual time
    policy = ComputingPolicy(time, compute_s=0.001, stall_call=3, stall_s=0.03)
    result = ControlLoop(manifest, policy, backend, duration_s=0.4, ramp_s=0.1, damp_s=0.04, realtime=True,
                         clock=time.clock, sleep=time.sleep).run()  # fmt: skip
    assert result.trip is None and result.end_reason == "duration" and result.policy_steps == 15
    assert policy.calls == 16  # the loop tries the policy's output shape once before the backend starts
    t = result.timing
    # 20 periods (5 ramp, 15 policy) of 20 ms. The 3rd policy period computes for 30 ms, past its deadline: one
    # overrun, and the next period starts at once, 30 ms after it, on a schedule that restarts from then.
    assert t.realtime and t.periods == 19 and t.overruns == 1
    assert t.period_mean == pytest.approx((18 * 0.02 + 0.03) / 19)
    assert (t.period_min, t.period_max, t.jitter_max) == pytest.approx((0.02, 0.03, 0.01))
    assert (t.compute_mean, t.compute_max) == pytest.approx(((14 * 0.001 + 0.03) / 20, 0.03))
    assert "overruns 1" in t.line()


def test_realtime_pacing_on_the_real_clock(manifest: Manifest) -> None:
    """The default clock and sleep: what holds however loaded the machine (a stall only makes periods longer)."""
    backend = ReplayBackend(standing_states(100, manifest.array("default_pose")))
    result = ControlLoop(manifest, ConstantPolicy(), backend, duration_s=0.4, ramp_s=0.1, damp_s=0.04,
                         safety=STALL_PROOF_WATCHDOG, realtime=True).run()  # fmt: skip
    t = result.timing
    assert result.trip is None and t.realtime and t.periods == 19
    # Paced by sleeping to deadlines a period apart: a late wake-up shortens the next period, never the mean.
    assert t.period_mean >= 0.0195
    rows = result.rows
    assert rows[-1]["t"] - rows[0]["t"] >= 0.4


def test_realtime_only_backends_refuse_lockstep(manifest: Manifest) -> None:
    backend = SimBackend(manifest, realtime=True)
    with pytest.raises(BfcError, match="real time"):
        ControlLoop(manifest, ConstantPolicy(), backend, realtime=False).run()


def test_policy_of_the_wrong_shape_is_refused_before_start(manifest: Manifest) -> None:
    class Wide(ConstantPolicy):
        action_dim = 13

    backend = ReplayBackend(standing_states(5, manifest.array("default_pose")))
    with pytest.raises(BfcError, match="manifest says 45 -> 12"):
        ControlLoop(manifest, Wide(), backend, realtime=False).run()
    assert backend.events == []


def test_bad_command_is_refused(manifest: Manifest) -> None:
    backend = ReplayBackend(standing_states(5, manifest.array("default_pose")))
    with pytest.raises(BfcError, match="3 finite numbers"):
        ControlLoop(manifest, ConstantPolicy(), backend, command=(0.5, 0.0))
