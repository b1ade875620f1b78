"""The Go1 low-level UDP wire format of ``unitree-legged-sdk`` 3.8 (PyPI wheel), and a fake robot that speaks it.

The SDK's Python bindings do not hand out the raw bytes (``UDP.GetRecv(str)`` copies into a temporary), so the
format below was measured on the loopback interface: ``UDP.Send()`` after ``SetSend(LowCmd)`` with known values,
and packets sent to ``UDP.Recv()`` / ``GetRecv(LowState)``. The packed structs are not the C structs: gains and
torques travel as scaled integers.

LowCmd, 614 bytes: header (``head = FE EF``, ``levelFlag = 0xFF``, ``frameReserve``, ``SN[2]``, ``version[2]`` u32,
``bandWidth`` u16) = 22 bytes; 20 motors of 27 bytes from offset 22: ``mode`` u8, ``q`` f32, ``dq`` f32,
``tau * 256`` i16, ``Kp * 32`` u16, ``Kd * 16`` u16 (truncated), 12 reserved; ``bms`` 4; ``wirelessRemote`` 40;
``reserve`` u32; ``crc`` u32 at 610 over bytes ``[0, 608)``.

LowState, 807 bytes: the same 22-byte header; IMU at 22: ``quaternion`` 4 f32 ``(w, x, y, z)``, ``gyroscope``
3 f32, ``accelerometer`` 3 f32, ``rpy`` 3 f32, ``temperature`` i8; 20 motors of 32 bytes from offset 75:
``mode`` u8, ``q`` f32, ``dq`` f32, ``ddq`` i16, ``tauEst * 256`` i16, ``q_raw`` f32, ``dq_raw`` f32, ``ddq_raw``
i16, ``temperature`` i8, 8 reserved; ``bms`` 24 at 715; ``footForce`` 4 i16 at 739; ``footForceEst`` 4 i16 at 747;
``tick`` u32 at 755; ``wirelessRemote`` 40 at 759; ``reserve`` u32 at 799; ``crc`` u32 at 803 over ``[0, 800)``.
The SDK drops a packet whose CRC is wrong (``Recv()`` returns -3).

CRC: Unitree's ``crc32_core``, polynomial ``0x04C11DB7``, initial value ``0xFFFFFFFF``, over little-endian 32-bit
words, MSB first, no final XOR.

:class:`FakeGo1` is a UDP peer bound to 127.0.0.1 only: it decodes every LowCmd it receives, records it, moves its
joints toward position targets (first order) and answers each command with a LowState, or stops answering
(``silent_after``), or keeps answering with frozen sensors and the same ``tick`` (``freeze_after``), to exercise
the staleness check. It is for tests and dry runs; it is not a simulator.
"""

from __future__ import annotations

import socket
import struct
import threading
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "LOW_CMD_LENGTH",
    "LOW_STATE_LENGTH",
    "POS_STOP_F",
    "VEL_STOP_F",
    "DecodedMotorCmd",
    "FakeGo1",
    "crc32_core",
    "decode_low_cmd",
    "encode_low_state",
]

LOW_CMD_LENGTH = 614
LOW_STATE_LENGTH = 807
POS_STOP_F = 2.146e9
"""The SDK's "no position target" flag value of ``MotorCmd.q``."""
VEL_STOP_F = 16000.0
"""The SDK's "no velocity target" flag value of ``MotorCmd.dq``."""
NUM_MOTORS = 20
_HEADER = 22
_CMD_MOTOR = struct.Struct("<BffhHH12x")
_STATE_IMU = struct.Struct("<4f3f3f3fb")
_STATE_MOTOR = struct.Struct("<Bffhhffhb8x")
_STATE_MOTOR_AT = _HEADER + _STATE_IMU.size


def _crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte << 24
        for _ in range(8):
            crc = ((crc << 1) ^ 0x04C11DB7) & 0xFFFFFFFF if crc & 0x80000000 else (crc << 1) & 0xFFFFFFFF
        table.append(crc)
    return tuple(table)


_CRC_TABLE = _crc_table()


def crc32_core(data: bytes) -> int:
    """Unitree's CRC of ``data`` (a multiple of 4 bytes, little-endian words).

    Unitree's bitwise ``crc32_core`` (data bit XORed in after the shift) equals the MSB-first CRC-32/MPEG-2 over
    each word's big-endian bytes; this is its table-driven form (:func:`_crc32_core_bitwise` is the reference).

    Example:
        >>> hex(crc32_core(bytes(8)))
        '0x6904bb59'
        >>> crc32_core(bytes(range(64))) == _crc32_core_bitwise(bytes(range(64)))
        True
    """
    crc = 0xFFFFFFFF
    table = _CRC_TABLE
    view = memoryview(data)
    for i in range(0, len(data) - len(data) % 4, 4):
        for b in (view[i + 3], view[i + 2], view[i + 1], view[i]):
            crc = ((crc << 8) & 0xFFFFFFFF) ^ table[(crc >> 24) ^ b]
    return crc


def _crc32_core_bitwise(data: bytes) -> int:
    """Unitree's ``crc32_core`` bit by bit, as in the SDK's sources."""
    crc = 0xFFFFFFFF
    poly = 0x04C11DB7
    for (word,) in struct.iter_unpack("<I", data):
        bit = 1 << 31
        for _ in range(32):
            crc = ((crc << 1) & 0xFFFFFFFF) ^ poly if crc & 0x80000000 else (crc << 1) & 0xFFFFFFFF
            if word & bit:
                crc ^= poly
            bit >>= 1
    return crc


@dataclass(frozen=True)
class DecodedMotorCmd:
    """One motor's command as it travels on the wire (``tau``, ``kp``, ``kd`` after the SDK's scaling)."""

    mode: int
    q: float
    dq: float
    tau: float
    kp: float
    kd: float


def decode_low_cmd(packet: bytes) -> tuple[list[DecodedMotorCmd], bool]:
    """Decode a LowCmd packet; returns the 20 motor commands and whether the CRC is right."""
    if len(packet) != LOW_CMD_LENGTH:
        raise ValueError(f"a LowCmd packet has {LOW_CMD_LENGTH} bytes, got {len(packet)}")
    motors = []
    for i in range(NUM_MOTORS):
        mode, q, dq, tau, kp, kd = _CMD_MOTOR.unpack_from(packet, _HEADER + i * _CMD_MOTOR.size)
        motors.append(DecodedMotorCmd(mode, q, dq, tau / 256.0, kp / 32.0, kd / 16.0))
    (crc,) = struct.unpack_from("<I", packet, 610)
    return motors, crc == crc32_core(packet[:608])


def encode_low_state(
    q: np.ndarray,
    dq: np.ndarray,
    tau_est: np.ndarray,
    quat: np.ndarray,
    gyro: np.ndarray,
    tick: int = 0,
    accelerometer: np.ndarray | None = None,
) -> bytes:
    """A LowState packet (motor order) the SDK's ``Recv()`` accepts.

    Args:
        q: Motor positions (rad), SDK order. Shape: ``[n <= 20]``.
        dq: Motor velocities (rad/s). Shape: ``[n]``.
        tau_est: Estimated torques (N m; sent as ``int16(tau * 256)``). Shape: ``[n]``.
        quat: IMU quaternion ``(w, x, y, z)``. Shape: ``[4]``.
        gyro: IMU angular velocity (rad/s). Shape: ``[3]``.
        tick: The robot's microsecond tick.
        accelerometer: IMU acceleration (m/s^2). Shape: ``[3]``; default ``(0, 0, 9.81)``.
    """
    packet = bytearray(LOW_STATE_LENGTH)
    packet[0:4] = bytes([0xFE, 0xEF, 0xFF, 0x00])
    acc = (0.0, 0.0, 9.81) if accelerometer is None else tuple(float(v) for v in accelerometer)
    _STATE_IMU.pack_into(packet, _HEADER, *map(float, quat), *map(float, gyro), *acc, 0.0, 0.0, 0.0, 30)
    for i in range(len(q)):
        t = int(np.clip(round(float(tau_est[i]) * 256.0), -32768, 32767))
        _STATE_MOTOR.pack_into(
            packet, _STATE_MOTOR_AT + i * _STATE_MOTOR.size, 0x0A, float(q[i]), float(dq[i]), 0, t,
            float(q[i]), float(dq[i]), 0, 30,
        )  # fmt: skip
    struct.pack_into("<I", packet, 755, tick & 0xFFFFFFFF)
    struct.pack_into("<I", packet, 803, crc32_core(bytes(packet[:800])))
    return bytes(packet)


@dataclass
class FakeGo1:
    """A fake Go1 low-level controller on 127.0.0.1: decodes LowCmd, answers LowState.

    Args:
        q0: Starting joint positions, SDK motor order (rad). Shape: ``[12]``.
        quat: IMU orientation ``(w, x, y, z)`` it reports.
        follow: Fraction of the way each joint moves toward its position target per command (0: joints stay).
        silent_after: Stop answering after this many commands (still recording them); ``None``: always answer.
        freeze_after: After this many commands, keep answering with the state and ``tick`` of that moment (frozen
            sensors: packets arrive, nothing changes); ``None``: never freeze.
        gyro: IMU angular velocity it reports (rad/s).
        port: UDP port to bind on 127.0.0.1 (0: any free port; see :attr:`port` after :meth:`start`).
    """

    q0: np.ndarray
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    follow: float = 0.05
    silent_after: int | None = None
    freeze_after: int | None = None
    gyro: tuple[float, float, float] = (0.0, 0.0, 0.0)
    port: int = 0
    commands: list[list[DecodedMotorCmd]] = field(default_factory=list)
    """Every command received, decoded (20 motors each)."""
    bad_crc: int = 0
    """Commands whose CRC did not match."""
    frozen_replies: int = 0
    """States sent while frozen (``freeze_after``): the same packet, the same tick."""

    def __post_init__(self) -> None:
        self.q = np.array(self.q0, dtype=np.float64)
        self.dq = np.zeros_like(self.q)
        self.tau = np.zeros_like(self.q)
        self._sock: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._t0 = time.monotonic()

    def start(self) -> FakeGo1:
        """Bind 127.0.0.1 and serve in a thread."""
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind(("127.0.0.1", self.port))
        self._sock.settimeout(0.02)
        self.port = int(self._sock.getsockname()[1])
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name="bfc-fake-go1", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving and close the socket."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def received(self) -> list[list[DecodedMotorCmd]]:
        """A copy of the commands received so far."""
        with self._lock:
            return list(self.commands)

    def wait_idle(self, quiet_s: float = 0.1, timeout_s: float = 5.0) -> list[list[DecodedMotorCmd]]:
        """Wait until no command arrived for ``quiet_s`` (the backlog is drained); return the commands."""
        deadline = time.monotonic() + timeout_s
        count, since = -1, time.monotonic()
        while time.monotonic() < deadline:
            now_count = len(self.received())
            if now_count != count:
                count, since = now_count, time.monotonic()
            elif time.monotonic() - since >= quiet_s:
                break
            time.sleep(0.01)
        return self.received()

    def _serve(self) -> None:
        assert self._sock is not None
        n = len(self.q)
        frozen: bytes | None = None
        while not self._stop.is_set():
            try:
                packet, addr = self._sock.recvfrom(2048)
            except (TimeoutError, OSError):
                continue
            if addr[0] != "127.0.0.1" or len(packet) != LOW_CMD_LENGTH:
                continue
            motors, ok = decode_low_cmd(packet)
            with self._lock:
                self.commands.append(motors)
                self.bad_crc += 0 if ok else 1
                count = len(self.commands)
            previous = self.q.copy()
            for i in range(n):
                m = motors[i]
                if m.kp > 0 and abs(m.q) < 1e3:
                    self.q[i] += self.follow * (m.q - self.q[i])
                self.tau[i] = m.kp * (m.q - self.q[i]) * (abs(m.q) < 1e3) - m.kd * self.dq[i] + m.tau
            self.dq = (self.q - previous) / 0.002
            if self.silent_after is not None and count > self.silent_after:
                continue
            if self.freeze_after is not None and count > self.freeze_after:
                if frozen is None:
                    frozen = encode_low_state(self.q, self.dq, self.tau, np.asarray(self.quat), np.asarray(self.gyro),
                                              int((time.monotonic() - self._t0) * 1e6))  # fmt: skip
                reply = frozen
                self.frozen_replies += 1
            else:
                tick = int((time.monotonic() - self._t0) * 1e6)
                reply = encode_low_state(self.q, self.dq, self.tau, np.asarray(self.quat), np.asarray(self.gyro), tick)
            try:
                self._sock.sendto(reply, addr)
            except OSError:
                continue
