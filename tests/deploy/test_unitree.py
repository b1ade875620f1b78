"""The Unitree SDK backend without a robot: packing against the SDK's own structures, the wire format, and a
fake Go1 on 127.0.0.1 (the SDK's UDP accepts a loopback target). No packet leaves 127.0.0.1."""

from __future__ import annotations

import socket
import struct
import time

import numpy as np
import pytest

from bfc.deploy.backends.base import RobotState
from bfc.deploy.backends.unitree import POS_STOP_F, UnitreeBackend, pack_damping, pack_position, unpack_state
from bfc.deploy.backends.unitree_wire import (
    LOW_CMD_LENGTH,
    FakeGo1,
    crc32_core,
    decode_low_cmd,
    encode_low_state,
)
from bfc.deploy.loop import ControlLoop
from bfc.deploy.manifest import Manifest, ManifestMismatch
from bfc.deploy.safety import TripReason
from bfc.envs.go1.model import DEFAULT_POSE
from bfc.errors import BfcError
from tests.deploy.helpers import STALL_PROOF_WATCHDOG, ConstantPolicy, SlowPolicy

sdk = pytest.importorskip("unitree_legged_sdk.robot_interface")
LOOPBACK = "127.0.0.1"
PERMUTED = (3, 4, 5, 0, 1, 2, 9, 10, 11, 6, 7, 8)  # policy joint j -> SDK motor: a non-identity remap


def test_refuses_without_confirmation(manifest: Manifest) -> None:
    for confirmed in (False, "yes", 1):
        with pytest.raises(BfcError, match="without confirmation") as e:
            UnitreeBackend(manifest, confirmed=confirmed, target_ip=LOOPBACK)  # type: ignore[arg-type]
        assert "--yes-real-robot" in str(e.value)


def test_pack_position_remaps_clips_and_sets_gains() -> None:
    cmd = sdk.LowCmd()
    udp = sdk.UDP(0xFF, 0, LOOPBACK, 9)  # never sends: only InitCmdData
    udp.InitCmdData(cmd)
    targets = DEFAULT_POSE + 0.01 * np.arange(12)  # inside the SDK's limits (legs swap, joint types stay)
    targets[4] = 9.0  # a thigh target far beyond the SDK's limit (2.966): PositionLimit clips it
    kp, kd = np.full(12, 20.0), np.full(12, 0.5)
    kp[0], kd[1] = 500.0, -3.0  # clipped to [0, kp_max] / [0, kd_max]
    pack_position(cmd, targets, kp, kd, PERMUTED, kp_max=100.0, safety=sdk.Safety(sdk.LeggedType.Go1))
    for j, motor in enumerate(PERMUTED):
        m = cmd.motorCmd[motor]
        assert m.mode == 0x0A and m.dq == 0.0 and m.tau == 0.0
        if j != 4:
            assert m.q == pytest.approx(targets[j], abs=1e-6)
        assert m.Kd == pytest.approx(0.0 if j == 1 else 0.5)
        assert m.Kp == pytest.approx(100.0 if j == 0 else 20.0)
    assert cmd.motorCmd[PERMUTED[4]].q == pytest.approx(2.966, abs=1e-3)
    for motor in range(12, 20):  # the 8 unused slots stay passive
        assert cmd.motorCmd[motor].q == pytest.approx(POS_STOP_F) and cmd.motorCmd[motor].Kp == 0.0
    with pytest.raises(ValueError, match="non-finite"):
        pack_position(cmd, np.full(12, np.nan), kp, kd, PERMUTED)


def test_pack_damping() -> None:
    cmd = sdk.LowCmd()
    pack_damping(cmd, PERMUTED, kd=1.5)
    for motor in range(12):
        m = cmd.motorCmd[motor]
        assert m.Kp == 0.0 and m.Kd == pytest.approx(1.5) and m.q == pytest.approx(POS_STOP_F) and m.tau == 0.0


def test_unpack_state_remaps() -> None:
    state = sdk.LowState()
    for i in range(12):
        state.motorState[i].q = 0.1 * i
        state.motorState[i].dq = -float(i)
        state.motorState[i].tauEst = 0.5 * i
    state.imu.quaternion = [0.9, 0.1, 0.2, 0.3]
    state.imu.gyroscope = [1.0, 2.0, 3.0]
    s = unpack_state(state, PERMUTED, timestamp=4.0)
    np.testing.assert_allclose(s.q, 0.1 * np.array(PERMUTED), atol=1e-6)
    np.testing.assert_allclose(s.qd, -np.array(PERMUTED, dtype=float))
    np.testing.assert_allclose(s.tau_est, 0.5 * np.array(PERMUTED), atol=1e-6)
    np.testing.assert_allclose(s.quat, [0.9, 0.1, 0.2, 0.3], atol=1e-6)
    assert s.timestamp == 4.0 and isinstance(s, RobotState)


def _peer() -> socket.socket:
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.bind((LOOPBACK, 0))
    peer.settimeout(2.0)
    return peer


def test_wire_format_low_cmd_from_the_sdk() -> None:
    """What the SDK puts on the wire for a packed command, decoded by bfc's codec (CRC included)."""
    peer = _peer()
    udp = sdk.UDP(0xFF, 0, LOOPBACK, peer.getsockname()[1])
    cmd = sdk.LowCmd()
    udp.InitCmdData(cmd)
    targets = np.linspace(-1.0, 1.0, 12)  # no PositionLimit here: the raw values travel
    pack_position(cmd, targets, np.full(12, 20.0), np.full(12, 0.5), PERMUTED)
    cmd.motorCmd[PERMUTED[3]].tau = -2.5
    udp.SetSend(cmd)
    assert udp.Send() == LOW_CMD_LENGTH
    packet, _ = peer.recvfrom(2048)
    peer.close()
    motors, crc_ok = decode_low_cmd(packet)
    assert crc_ok and packet[:3] == bytes([0xFE, 0xEF, 0xFF])
    for j, motor in enumerate(PERMUTED):
        m = motors[motor]
        assert (m.mode, m.kp, m.kd) == (0x0A, 20.0, 0.5)
        assert m.q == pytest.approx(targets[j], abs=1e-6)
    assert motors[PERMUTED[3]].tau == -2.5
    assert motors[15].q == pytest.approx(POS_STOP_F, rel=1e-6)


def test_wire_format_low_state_to_the_sdk() -> None:
    """A LowState built by bfc's codec is accepted by the SDK's Recv() and reads back through GetRecv()."""
    peer = _peer()
    udp = sdk.UDP(0xFF, 0, LOOPBACK, peer.getsockname()[1])
    cmd = sdk.LowCmd()
    udp.InitCmdData(cmd)
    udp.SetSend(cmd)
    udp.Send()  # so the peer learns the SDK's (ephemeral) port
    _, sdk_addr = peer.recvfrom(2048)
    q, dq, tau = np.linspace(-1, 1, 12), np.linspace(2, 3, 12), np.linspace(-5, 5, 12)
    packet = encode_low_state(q, dq, tau, np.array([0.8, 0.2, 0.4, 0.4]), np.array([0.1, -0.2, 0.3]), tick=1234)
    peer.sendto(packet, sdk_addr)
    corrupt = bytearray(packet)
    corrupt[100] ^= 0xFF
    time.sleep(0.05)
    assert udp.Recv() == 0
    state = sdk.LowState()
    udp.GetRecv(state)
    s = unpack_state(state, tuple(range(12)), 0.0)
    np.testing.assert_allclose(s.q, q, atol=1e-6)
    np.testing.assert_allclose(s.qd, dq, atol=1e-6)
    np.testing.assert_allclose(s.tau_est, tau, atol=1 / 256)
    np.testing.assert_allclose(s.quat, [0.8, 0.2, 0.4, 0.4], atol=1e-6)
    np.testing.assert_allclose(s.gyro, [0.1, -0.2, 0.3], atol=1e-6)
    assert state.tick == 1234
    peer.sendto(bytes(corrupt), sdk_addr)  # a bad CRC is dropped by the SDK
    time.sleep(0.05)
    assert udp.Recv() == -3
    peer.close()
    assert crc32_core(packet[:800]) == struct.unpack_from("<I", packet, 803)[0]


def _kinds(commands: list) -> list[str]:
    """Runs of command kinds: passive (zero gains), pos (Kp > 0), damp (Kp = 0, Kd > 0)."""
    runs: list[str] = []
    for motors in commands:
        m = motors[0]
        kind = "pos" if m.kp > 0 else ("damp" if m.kd > 0 else "passive")
        if not runs or runs[-1] != kind:
            runs.append(kind)
    return runs


def test_loopback_fake_robot_full_run(manifest: Manifest) -> None:
    """ramp -> policy -> damping against a fake Go1 over the SDK's real UDP path, in real time."""
    fake = FakeGo1(q0=np.array([0.0, 1.15, -2.8] * 4)).start()
    try:
        backend = UnitreeBackend(manifest, confirmed=True, local_port=0, target_ip=LOOPBACK, target_port=fake.port)
        result = ControlLoop(manifest, ConstantPolicy(), backend, duration_s=0.8, ramp_s=0.4, damp_s=0.1,
                             safety=STALL_PROOF_WATCHDOG, realtime=True).run()  # fmt: skip
        commands = fake.wait_idle()
    finally:
        fake.stop()
    assert result.trip is None and result.end_reason == "duration"
    assert result.ramp_steps == 26 and result.policy_steps == 14  # 1.3 rad of calf at the 0.05 rad/period cap
    # States kept coming (no stale-state trip above); how many depends on the CPU's load, which starves these
    # Python threads: 148 received of 311 sent alone beside two trainings, 67 in a full CI beside them. A floor.
    assert fake.bad_crc == 0 and backend.received >= 10
    assert _kinds(commands) == ["passive", "pos", "damp"]  # state-only first, damping last
    default = manifest.array("default_pose")
    last_pos = [c for c in commands if c[0].kp > 0][-1]
    for j, motor in enumerate(manifest.motor_index):
        assert last_pos[motor].q == pytest.approx(default[j], abs=1e-6)
        assert (last_pos[motor].kp, last_pos[motor].kd) == (20.0, 0.5)
    np.testing.assert_allclose(fake.q, default, atol=0.02)  # the fake followed the ramp to the default pose


def test_loopback_watchdog_when_the_robot_goes_silent(manifest: Manifest) -> None:
    fake = FakeGo1(q0=manifest.array("default_pose"), silent_after=150).start()  # about 0.3 s of answers
    try:
        backend = UnitreeBackend(manifest, confirmed=True, local_port=0, target_ip=LOOPBACK, target_port=fake.port)
        # Only the silence may trip it, not the command watchdog after a scheduler stall.
        result = ControlLoop(manifest, ConstantPolicy(), backend, duration_s=2.0, ramp_s=0.1, damp_s=0.1,
                             safety=STALL_PROOF_WATCHDOG, realtime=True).run()  # fmt: skip
        commands = fake.wait_idle()
    finally:
        fake.stop()
    assert result.trip is not None and result.trip.reason is TripReason.STALE_STATE
    assert _kinds(commands)[-1] == "damp" and _kinds(commands).count("damp") == 1  # nothing but damping after


def test_manifest_mismatch_opens_no_socket(manifest: Manifest) -> None:
    isaac = tuple(f"{leg}_{p}_joint" for leg in ("FL", "FR", "RL", "RR") for p in ("hip", "thigh", "calf"))
    data = manifest.model_dump()
    data["motor_order"], data["motor_index"] = isaac, tuple(isaac.index(j) for j in manifest.joints)
    wrong = Manifest.model_validate(data)  # a bundle that believes the robot numbers its motors Isaac-style
    fake = FakeGo1(q0=manifest.array("default_pose")).start()
    try:
        backend = UnitreeBackend(wrong, confirmed=True, local_port=0, target_ip=LOOPBACK, target_port=fake.port)
        with pytest.raises(ManifestMismatch, match="motor order"):
            ControlLoop(wrong, ConstantPolicy(), backend, duration_s=0.5, realtime=True).run()
        time.sleep(0.1)
        assert backend.udp is None and fake.received() == []  # nothing was sent, not even a passive command
    finally:
        fake.stop()


# -- trust: the watchdog in the exchange thread, staleness by the robot's tick, the IMU quaternion -------------------
def _fake_run(manifest: Manifest, fake: FakeGo1, policy=None, **kw):
    """One real-time loop against ``fake`` over the SDK's UDP; returns the result and every command received."""
    fake.start()
    try:
        backend = UnitreeBackend(manifest, confirmed=True, local_port=0, target_ip=LOOPBACK, target_port=fake.port)
        kw = {"duration_s": 2.0, "ramp_s": 0.1, "damp_s": 0.1, "realtime": True} | kw
        result = ControlLoop(manifest, policy or ConstantPolicy(), backend, **kw).run()
        commands = fake.wait_idle()
    finally:
        fake.stop()
    return result, commands, backend


def test_loopback_watchdog_damps_a_stalled_policy(manifest: Manifest) -> None:
    """A 0.8 s policy stall: the exchange thread damps after 5 periods instead of resending the target 400 times."""
    fake = FakeGo1(q0=manifest.array("default_pose"))
    marks: dict[bool, int] = {}
    policy = SlowPolicy(
        stall_at=3, stall_s=0.8, on_stall=lambda starting: marks.setdefault(starting, len(fake.commands))
    )
    result, commands, _ = _fake_run(manifest, fake, policy)
    assert result.trip is not None and result.trip.reason is TripReason.WATCHDOG, result.trip
    during = commands[marks[True] : marks[False]]  # what the robot got while the loop was stuck
    held = sum(1 for motors in during if motors[0].kp > 0)
    # the target is held for the 0.1 s watchdog time of the 0.8 s (~50 packets at 500 Hz, not ~400), then damping
    assert held < 100 and held < 0.5 * len(during), (len(during), held)
    assert _kinds(during)[-1] == "damp"
    assert _kinds(commands) == ["passive", "pos", "damp"]  # nothing but damping after the trip


def test_loopback_frozen_sensors_are_stale_by_tick(manifest: Manifest) -> None:
    """Packets keep arriving with the same tick (frozen sensors): stale, although their arrival time advances."""
    fake = FakeGo1(q0=manifest.array("default_pose"), freeze_after=100)
    result, commands, _ = _fake_run(manifest, fake)
    assert result.trip is not None and result.trip.reason is TripReason.STALE_STATE, result.trip
    assert fake.frozen_replies > 10  # states kept coming after the freeze (about 50 at 500 Hz before the trip)
    assert _kinds(commands)[-1] == "damp" and _kinds(commands).count("damp") == 1
    ticks = {row["gt_tick"] for row in result.rows[-10:]}
    assert len(ticks) == 1  # the same tick, logged


@pytest.mark.parametrize(
    ("quat", "reason"),
    [((0.0, 0.0, 0.0, 0.0), TripReason.BAD_QUATERNION), ((np.nan, 0.0, 0.0, 1.0), TripReason.NONFINITE_STATE)],
    ids=["zero", "nan"],
)
def test_loopback_bad_imu_quaternion_trips_before_any_motion(manifest: Manifest, quat, reason) -> None:
    fake = FakeGo1(q0=manifest.array("default_pose"), quat=quat)
    result, commands, _ = _fake_run(manifest, fake, duration_s=0.5)
    assert result.trip is not None and result.trip.reason is reason and result.trip.step == 0, result.trip
    assert _kinds(commands) == ["passive", "damp"]  # never a position command


def test_tick_clock_unwraps_and_never_goes_back() -> None:
    from bfc.deploy.backends.unitree import TickClock

    clock = TickClock()
    assert clock.seconds(4_294_000_000) == pytest.approx(4294.0)
    assert clock.seconds(1_000) == pytest.approx(4294.967296 + 0.001)  # wrapped past 2^32 us
    assert clock.seconds(500) == pytest.approx(4294.968296)  # a step back: unchanged (stale), not new
    state = sdk.LowState()
    state.tick = 20_000
    assert unpack_state(state, tuple(range(12)), clock.seconds(state.tick)).extra["tick"] == 20_000.0
