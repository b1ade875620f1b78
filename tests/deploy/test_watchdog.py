"""The command watchdog (a stalled policy ends in damping, judged where commands reach the motors) and the loop
damping on any exception of the backend or the policy.

Backends: replay in real time (the watchdog in ``send`` and the loop's poll), sim in real time (its physics
thread), and the Unitree backend's 500 Hz exchange thread against the fake Go1 over the SDK's wire format
(test_unitree.py). In lock-step the watchdog is off: the world waits for the loop."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bfc.deploy.backends.base import CommandWatchdog, RobotState
from bfc.deploy.backends.replay import ReplayBackend, standing_states
from bfc.deploy.backends.sim import SimBackend
from bfc.deploy.log import load_log
from bfc.deploy.loop import ControlLoop
from bfc.deploy.manifest import Manifest
from bfc.deploy.safety import SafetyConfig, TripReason
from tests.deploy.helpers import ConstantPolicy, Recording, SlowPolicy, VirtualTime, assert_only_damping_after_trip

RAMP = 5


def _loop(manifest: Manifest, backend, policy, **kw) -> ControlLoop:
    kw = {"duration_s": 2.0, "ramp_s": RAMP * 0.02, "realtime": False, "damp_s": 0.1} | kw
    return ControlLoop(manifest, policy, backend, **kw)


@pytest.fixture
def stand(manifest: Manifest) -> list[RobotState]:
    return standing_states(200, manifest.array("default_pose"))


def test_stalled_policy_trips_the_watchdog_in_a_realtime_replay(manifest: Manifest, stand: list[RobotState]) -> None:
    """Call 4 (the 4th policy step, control step RAMP + 3) takes 0.3 s, more than 5 periods of 20 ms.

    On a virtual clock (loop, watchdog and stall alike), so that no scheduler stall trips the watchdog first."""
    time = VirtualTime()
    backend = ReplayBackend(stand)
    backend.watchdog = CommandWatchdog(clock=time.clock)
    policy = SlowPolicy(stall_at=4, stall_s=0.3, sleep=time.sleep)
    result = _loop(manifest, backend, policy, realtime=True, duration_s=1.0, clock=time.clock, sleep=time.sleep).run()
    assert result.trip is not None and result.trip.reason is TripReason.WATCHDOG, result.trip
    assert result.trip.step == RAMP + 3 and "no new position command for 0.3" in result.trip.message
    assert backend.events.count("send") == RAMP + 3  # the late target was never sent
    assert_only_damping_after_trip(backend.events)
    assert backend.watchdog.timeout_s == pytest.approx(0.1)


def test_replay_send_itself_refuses_a_late_command(manifest: Manifest, stand: list[RobotState]) -> None:
    """Where commands are sent: past the timeout the replay records damping, not the late target."""
    now = [0.0]
    backend = ReplayBackend(stand)
    backend.watchdog = CommandWatchdog(0.1, clock=lambda: now[0])
    backend.send(np.zeros(12), np.full(12, 20.0), np.full(12, 0.5))
    now[0] = 0.5
    backend.send(np.ones(12), np.full(12, 20.0), np.full(12, 0.5))
    assert backend.events == ["send", "damp"] and backend.watchdog.tripped


@pytest.mark.parametrize("kind", ["replay", "sim"])
def test_lockstep_waits_for_a_slow_policy(manifest: Manifest, stand: list[RobotState], kind: str) -> None:
    """Lock-step: the world only moves when the loop advances it, so a slow period holds nothing stale."""
    backend = ReplayBackend(stand) if kind == "replay" else Recording(SimBackend(manifest, init_pose="default"))
    result = _loop(manifest, backend, SlowPolicy(stall_at=4, stall_s=0.3), duration_s=0.4).run()
    assert result.trip is None and backend.watchdog.timeout_s is None


def test_watchdog_periods_come_from_the_safety_config(manifest: Manifest, stand: list[RobotState]) -> None:
    backend = ReplayBackend(stand)
    policy = SlowPolicy(stall_at=4, stall_s=0.3)
    safety = SafetyConfig(watchdog_periods=50)
    result = _loop(manifest, backend, policy, realtime=True, duration_s=0.4, safety=safety).run()
    assert result.trip is None and backend.watchdog.timeout_s == pytest.approx(1.0)  # 50 periods: 1 s > 0.3 s


def test_stalled_policy_trips_the_sim_physics_thread(manifest: Manifest) -> None:
    """Real time: the physics thread applies the held target at 500 Hz; it goes to damping during the stall."""
    sim = SimBackend(manifest, realtime=True, init_pose="default")
    seen: dict[bool, str] = {}
    policy = SlowPolicy(stall_at=3, stall_s=1.0, on_stall=lambda starting: seen.setdefault(starting, sim._mode))
    backend = Recording(sim)
    # A 15-period (0.3 s) watchdog against a 1 s stall: a loaded machine has stalled this process for 160 ms, which
    # would trip the default 5 periods before the policy's own stall.
    safety = SafetyConfig(watchdog_periods=15)
    result = _loop(manifest, backend, policy, realtime=True, duration_s=2.0, safety=safety).run()
    assert seen == {True: "position", False: "damp"}  # damping began while the policy was still stuck
    assert result.trip is not None and result.trip.reason is TripReason.WATCHDOG, result.trip
    assert_only_damping_after_trip(backend.events)
    assert sim._thread is None


def test_watchdog_latches_and_refuses_position_commands() -> None:
    now = [0.0]
    wd = CommandWatchdog(0.1, clock=lambda: now[0])
    assert not wd.poll() and wd.refresh()  # unarmed before the first command, then armed
    now[0] = 0.05
    assert wd.refresh() and not wd.tripped
    wd.release()  # damping: nothing held, nothing to go stale
    now[0] = 10.0
    assert not wd.poll()
    assert wd.refresh()
    now[0] = 10.2
    assert wd.poll() and wd.tripped and not wd.refresh()
    wd.release()
    assert wd.poll() and not wd.refresh()  # latched


# -- exceptions of the policy and the backend -------------------------------------------------------------------
class _FailingPolicy(ConstantPolicy):
    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self.calls == 3:
            raise RuntimeError("onnxruntime: bad alloc")
        return super().__call__(obs)


def test_policy_exception_damps_then_reraises(manifest: Manifest, stand: list[RobotState], tmp_path: Path) -> None:
    backend = ReplayBackend(stand)
    with pytest.raises(RuntimeError, match="bad alloc"):
        _loop(manifest, backend, _FailingPolicy(), log_path=tmp_path / "log.jsonl").run()
    assert_only_damping_after_trip(backend.events)
    assert backend.events.count("damp") == 5  # damp_s = 0.1
    _, meta = load_log(tmp_path / "log.jsonl")
    assert meta["trip"]["reason"] == "error" and meta["end_reason"] == "error"


def test_send_exception_damps_then_reraises(manifest: Manifest, stand: list[RobotState]) -> None:
    class BrokenSend(ReplayBackend):
        def send(self, targets: np.ndarray, kp: np.ndarray, kd: np.ndarray) -> None:
            if self.events.count("send") == 7:
                raise OSError("sendto: network unreachable")
            super().send(targets, kp, kd)

    backend = BrokenSend(stand)
    with pytest.raises(OSError, match="unreachable"):
        _loop(manifest, backend, ConstantPolicy()).run()
    assert_only_damping_after_trip(backend.events)


def test_a_failing_damp_command_is_retried_every_period(manifest: Manifest, stand: list[RobotState]) -> None:
    class FlakyDamp(ReplayBackend):
        failures = 1

        def damp(self) -> None:
            if self.failures:
                self.failures -= 1
                raise OSError("socket busy")
            super().damp()

    lines: list[str] = []
    backend = FlakyDamp(stand)
    result = _loop(manifest, backend, ConstantPolicy(), duration_s=0.3, echo=lines.append).run()
    assert result.end_reason == "duration" and backend.events.count("damp") == 4  # 5 periods, the first failed
    assert backend.events[-1] == "stop" and any(line.startswith("ERROR damping failed") for line in lines)
    assert result.damping_steps == 4

    class DeadDamp(ReplayBackend):
        def damp(self) -> None:
            raise OSError("socket closed")

    dead = DeadDamp(stand)
    with pytest.raises(OSError, match="socket closed"):  # never damped: not a silent success
        _loop(manifest, dead, ConstantPolicy(), duration_s=0.3).run()
    assert dead.events[-1] == "stop"
