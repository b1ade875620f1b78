"""SIGTERM, SIGHUP and SIGINT end a deploy run in damping; the previous handlers come back afterwards.

In-process through the replay backend (the signal is sent to this process from inside the loop), and end to end:
``bfc deploy go1 --backend sim`` in a child process, killed with SIGTERM / SIGHUP as a supervisor or a dropped
ssh session would."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bfc.deploy.backends.replay import ReplayBackend, standing_states
from bfc.deploy.log import load_log
from bfc.deploy.loop import ControlLoop
from bfc.deploy.manifest import Manifest
from bfc.deploy.safety import TripReason
from tests.deploy.conftest import REPO
from tests.deploy.helpers import ConstantPolicy, assert_only_damping_after_trip

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")


def _kill_self_at(read: int, *signals: signal.Signals):
    """An ``on_read`` hook that sends ``signals[i]`` to this process at read ``read + 3 i``."""

    def on_read(i: int) -> None:
        for n, sig in enumerate(signals):
            if i == read + 3 * n:
                os.kill(os.getpid(), sig)

    return on_read


@pytest.mark.parametrize(
    ("sig", "reason", "end", "previous"),
    [
        (signal.SIGTERM, TripReason.SIGNAL, "signal", signal.SIG_DFL),
        (signal.SIGHUP, TripReason.SIGNAL, "signal", signal.SIG_DFL),
        (signal.SIGTERM, TripReason.SIGNAL, "signal", "custom"),  # a handler of the embedding program
        (signal.SIGINT, TripReason.INTERRUPTED, "interrupted", signal.SIG_IGN),  # as in a background job
    ],
    ids=["SIGTERM", "SIGHUP", "SIGTERM-custom-handler", "SIGINT-ignored-before"],
)
def test_signal_damps_and_restores_the_handler(
    manifest: Manifest, tmp_path: Path, sig: signal.Signals, reason: TripReason, end: str, previous: object
) -> None:
    seen: list[int] = []
    handler = (lambda signum, frame: seen.append(signum)) if previous == "custom" else previous
    before = signal.signal(sig, handler)
    try:
        backend = ReplayBackend(standing_states(300, manifest.array("default_pose")), on_read=_kill_self_at(20, sig))
        loop = ControlLoop(manifest, ConstantPolicy(), backend, duration_s=3.0, ramp_s=0.1, damp_s=0.1,
                           realtime=False, log_path=tmp_path / "log.jsonl")  # fmt: skip
        result = loop.run()
        assert signal.getsignal(sig) is handler  # restored
    finally:
        signal.signal(sig, before)
    assert result.trip is not None and result.trip.reason is reason and result.end_reason == end, result.trip
    assert sig.name in result.trip.message and result.trip.step == 19
    assert_only_damping_after_trip(backend.events)
    assert result.damping_steps == 5  # damp_s = 0.1 s (the interrupted period is not logged)
    assert seen == []  # the loop's handler ran, not the embedding program's
    cols, meta = load_log(tmp_path / "log.jsonl")
    assert meta["trip"]["reason"] == reason.value and meta["end_reason"] == end
    assert (cols["phase"][-5:] == 2).all() and cols["phase"][-6] == 1


def test_a_second_signal_ends_the_damping_hold_not_the_damping(manifest: Manifest) -> None:
    # Known handlers first: under nohup (a CI started in the background) SIGHUP arrives as SIG_IGN.
    before = {sig: signal.signal(sig, signal.SIG_DFL) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        backend = ReplayBackend(
            standing_states(300, manifest.array("default_pose")),
            on_read=_kill_self_at(20, signal.SIGTERM, signal.SIGHUP),
        )
        result = ControlLoop(manifest, ConstantPolicy(), backend, duration_s=3.0, ramp_s=0.1, damp_s=1.0,
                             realtime=False).run()  # fmt: skip
        restored = {sig: signal.getsignal(sig) for sig in before}
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)
    assert result.trip.reason is TripReason.SIGNAL and "SIGTERM" in result.trip.message  # the first one counts
    assert_only_damping_after_trip(backend.events)
    assert 1 <= backend.events.count("damp") < 50  # the 1 s hold was cut short
    assert all(handler is signal.SIG_DFL for handler in restored.values())


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_cli_deploy_killed_by_a_signal_ends_in_damping(bundle: Path, tmp_path: Path, sig: signal.Signals) -> None:
    """The ``bfc deploy go1`` process: the signal trips the loop, damping runs, the log is closed, exit code 1."""
    log = tmp_path / "run.jsonl"
    cmd = [sys.executable, "-m", "bfc.cli", "deploy", "go1", str(bundle), "--backend", "sim", "--duration", "600",
           "--log", str(log)]  # fmt: skip
    child = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (log.is_file() and len(log.read_text().splitlines()) > 30):
            time.sleep(0.02)  # rows stream once the loop runs (its handlers are installed by then)
        child.send_signal(sig)
        out, _ = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 1, out  # a trip; before, the process died from the signal (-15 / -1), no damping
    assert "trip: signal at step" in out and sig.name in out, out
    cols, meta = load_log(log)
    assert meta["trip"]["reason"] == "signal" and meta["end_reason"] == "signal"
    assert (cols["phase"][-25:] == 2).all()  # damp_s = 0.5 s of damping rows at the end
