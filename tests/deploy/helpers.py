"""Test helpers for the deploy tests: policy stubs, a recording backend wrapper, bundle edits, assertions."""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from bfc.deploy.backends.base import Command, CommandWatchdog
from bfc.deploy.manifest import manifest_digest
from bfc.deploy.safety import SafetyConfig


class ConstantPolicy:
    """A policy stub: the same action every call (zeros: PD holds the default pose)."""

    obs_dim = 45
    action_dim = 12

    def __init__(self, value: float | np.ndarray = 0.0) -> None:
        self.value = np.broadcast_to(np.asarray(value, dtype=np.float32), (12,)).copy()
        self.calls = 0
        self.seen: list[np.ndarray] = []

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        self.calls += 1
        self.seen.append(np.array(obs))
        return self.value.copy()


class SlowPolicy(ConstantPolicy):
    """Zero actions, but call ``stall_at`` (0 is the pre-flight probe) sleeps ``stall_s`` first (a stalled policy).

    ``on_stall(start)`` is called with ``True`` before the sleep and ``False`` after it (to look at the robot
    side while the loop is stuck).
    """

    def __init__(
        self,
        stall_at: int,
        stall_s: float,
        on_stall: Callable[[bool], None] | None = None,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        super().__init__()
        self.stall_at, self.stall_s, self.on_stall, self.sleep = stall_at, stall_s, on_stall, sleep

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self.calls == self.stall_at:
            if self.on_stall:
                self.on_stall(True)
            self.sleep(self.stall_s)
            if self.on_stall:
                self.on_stall(False)
        return super().__call__(obs)


STALL_PROOF_WATCHDOG = SafetyConfig(watchdog_periods=1000)
"""Safety limits whose command watchdog (20 s) no scheduler stall can trip: for real-clock tests that wait for some
other event, on a loaded machine that has stalled this process for 100-160 ms, past the default 5 periods
(``tests/deploy/test_watchdog.py`` tests the watchdog itself)."""


class VirtualTime:
    """A clock that moves only when something sleeps on it or a stub policy computes: real-time pacing, exact and free
    of the scheduler (a loaded CI machine stalled real-clock runs for 100-160 ms, past the 5-period watchdog)."""

    def __init__(self) -> None:
        self.now = 1000.0

    def clock(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        assert seconds >= 0
        self.now += seconds


class Recording:
    """Wraps a backend and records every call, like the replay backend does."""

    def __init__(self, backend) -> None:
        self.inner = backend
        self.robot = backend.robot
        self.runs_itself = backend.runs_itself
        self.events: list[str] = []
        self.commands: list[Command] = []

    @property
    def watchdog(self) -> CommandWatchdog:
        return self.inner.watchdog

    def start(self) -> None:
        self.events.append("start")
        self.inner.start()

    def read_state(self):
        return self.inner.read_state()

    def send(self, targets, kp, kd) -> None:
        self.events.append("send")
        self.commands.append(Command("position", np.array(targets), np.array(kp), np.array(kd)))
        self.inner.send(targets, kp, kd)

    def damp(self) -> None:
        self.events.append("damp")
        self.commands.append(Command("damp", None, None, None))
        self.inner.damp()

    def advance(self, dt: float) -> None:
        self.inner.advance(dt)

    def stop(self) -> None:
        self.events.append("stop")
        self.inner.stop()


def assert_only_damping_after_trip(events: list[str]) -> None:
    """After the first damp, nothing but damping until the final stop (and at least one damp, then stop)."""
    assert "damp" in events, events
    first = events.index("damp")
    tail = events[first:]
    assert tail[-1] == "stop", tail[-5:]
    assert set(tail[:-1]) == {"damp"}, f"non-damping command after the trip: {tail}"


def edit_bundle(
    bundle: Path, dest: Path, change: Callable[[dict[str, Any], Path], None], redigest: bool = True
) -> Path:
    """A copy of ``bundle`` at ``dest`` whose manifest.json went through ``change(data, dest)``.

    With ``redigest`` the digest is recomputed, so the refusal tested is the field check, not the digest's.
    """
    shutil.copytree(bundle, dest, ignore=shutil.ignore_patterns("logs"))
    path = dest / "manifest.json"
    data = json.loads(path.read_text())
    change(data, dest)
    if redigest and "digest" in data:
        data["digest"] = manifest_digest(data)
    path.write_text(json.dumps(data, indent=2))
    return dest
