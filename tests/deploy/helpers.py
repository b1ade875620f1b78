"""Test helpers for the deploy tests: policy stubs, a recording backend wrapper, assertions."""

from __future__ import annotations

import numpy as np

from bfc.deploy.backends.base import Command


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


class Recording:
    """Wraps a backend and records every call, like the replay backend does."""

    def __init__(self, backend) -> None:  # noqa: ANN001
        self.inner = backend
        self.robot = backend.robot
        self.runs_itself = backend.runs_itself
        self.events: list[str] = []
        self.commands: list[Command] = []

    def start(self) -> None:
        self.events.append("start")
        self.inner.start()

    def read_state(self):  # noqa: ANN201
        return self.inner.read_state()

    def send(self, targets, kp, kd) -> None:  # noqa: ANN001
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
