"""The A1 low-level UDP wire format (legged_sdk 3.2–3.3.x, compressed packets).

Written from the documented layout (``shared/design/A1_ROBOT.md``); little-endian throughout.

Command, 610 bytes::

    0   levelFlag u8 | 1 commVersion u16 | 3 robotID u16 | 5 SN u32 | 9 bandWidth u8
    10 + 27·i, i = 0…19: mode u8, q f32, dq f32, tau i16 (τ·256), Kp i16 (Kp·32),
                         Kd i16 (Kd·16), reserve u32[3]
    550 led 4 × RGB u8 | 562 wirelessRemote 40 B | 602 reserve u32 | 606 crc u32

State, 771 bytes::

    0   header (as above, 10 B)
    10  IMU: quaternion f32[4] (w, x, y, z), gyroscope f32[3], accelerometer f32[3], rpy f32[3],
        temperature i8
    63 + 32·i, i = 0…19: mode u8, q f32, dq f32, ddq i16, tauEst i16 (τ·256), q_raw f32,
                         dq_raw f32, ddq_raw i16, temperature i8, reserve u32[2]
    703 footForce i16[4] | 711 footForceEst i16[4] | 719 tick u32 (µs)
    723 wirelessRemote 40 B | 763 reserve u32 | 767 crc u32

Floats become the scaled integers by truncation toward zero. Only motors 0–11 are used
(A1 order FR, FL, RR, RL × hip, thigh, calf). The CRC is CRC-32 with polynomial 0x04C11DB7,
initial value 0xFFFFFFFF, no reflection and no final XOR, over the packet's 32-bit
little-endian words fed most-significant byte first, excluding the CRC word itself.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field

import numpy as np

from semloco.robot.a1 import NUM_JOINTS, NUM_LEGS
from semloco.robot.types import MotorCommand, RobotState

LOW_LEVEL = 0xFF
"""``levelFlag`` of low-level (joint) packets."""
MODE_SERVO = 0x0A
MODE_DAMPING = 0x00
NUM_MOTORS = 20
COMMAND_SIZE = 610
STATE_SIZE = 771
TAU_SCALE, KP_SCALE, KD_SCALE = 256.0, 32.0, 16.0

_HEADER = struct.Struct("<BHHIB")  # levelFlag, commVersion, robotID, SN, bandWidth (10 B)
_CMD_MOTOR = struct.Struct("<BffhhhIII")  # 27 B
_STATE_IMU = struct.Struct("<4f3f3f3fb")  # 53 B
_STATE_MOTOR = struct.Struct("<BffhhffhbII")  # 32 B
_CMD_MOTORS_AT, _CMD_LED_AT, _CMD_REMOTE_AT, _CMD_CRC_AT = 10, 550, 562, 606
_ST_IMU_AT, _ST_MOTORS_AT, _ST_FOOT_AT, _ST_TICK_AT, _ST_REMOTE_AT, _ST_CRC_AT = 10, 63, 703, 719, 723, 767
_INT16 = (-32768, 32767)


class WireError(ValueError):
    """A packet that cannot be trusted: wrong length, bad CRC, wrong level flag, non-finite."""


@dataclass(frozen=True)
class Header:
    """The 10-byte packet header."""

    level_flag: int = LOW_LEVEL
    comm_version: int = 0
    robot_id: int = 0
    sn: int = 0
    band_width: int = 0


@dataclass
class CommandPacket:
    """A decoded command: per-motor arrays of all 20 motor slots (A1 uses 0–11)."""

    header: Header
    mode: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    led: bytes = bytes(12)
    wireless_remote: bytes = bytes(40)

    def to_motor_command(self) -> MotorCommand:
        """The first 12 motors as a `MotorCommand` (motors in damping mode get zero gains)."""
        on = self.mode[:NUM_JOINTS] == MODE_SERVO
        return MotorCommand(
            q_des=self.q[:NUM_JOINTS].astype(float),
            dq_des=self.dq[:NUM_JOINTS].astype(float),
            kp=np.where(on, self.kp[:NUM_JOINTS], 0.0),
            kd=self.kd[:NUM_JOINTS].astype(float),
            tau_ff=np.where(on, self.tau[:NUM_JOINTS], 0.0),
        )


@dataclass
class StatePacket:
    """A decoded state."""

    header: Header
    quat_wxyz: np.ndarray
    gyro_radps: np.ndarray
    acc_mps2: np.ndarray
    rpy_rad: np.ndarray
    imu_temperature: int
    mode: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau_est: np.ndarray
    temperature: np.ndarray
    foot_force: np.ndarray
    foot_force_est: np.ndarray
    tick_us: int
    wireless_remote: bytes = field(default=bytes(40))

    def to_robot_state(self) -> RobotState:
        """The A1's `RobotState` (time from ``tick``, in seconds)."""
        return RobotState(
            t_s=self.tick_us * 1e-6,
            q=self.q[:NUM_JOINTS].astype(float),
            dq=self.dq[:NUM_JOINTS].astype(float),
            tau_est=self.tau_est[:NUM_JOINTS].astype(float),
            quat_wxyz=self.quat_wxyz.astype(float),
            gyro_radps=self.gyro_radps.astype(float),
            acc_mps2=self.acc_mps2.astype(float),
            foot_force_n=self.foot_force.astype(float),
        )


# --- CRC ----------------------------------------------------------------------------------------
_BITREV8 = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))


def crc32_words(data: bytes) -> int:
    """The A1 CRC of ``data``'s complete 32-bit little-endian words (trailing bytes ignored).

    CRC-32, polynomial 0x04C11DB7, init 0xFFFFFFFF, not reflected, no final XOR, each word fed
    most-significant byte first. Computed through zlib's (reflected) CRC-32 on bit-reversed
    bytes: the two are mirror images of each other.
    """
    words = len(data) // 4
    msb_first = np.frombuffer(data, np.uint8, count=4 * words).reshape(words, 4)[:, ::-1].tobytes()
    reflected = zlib.crc32(msb_first.translate(_BITREV8)) ^ 0xFFFFFFFF
    return int(f"{reflected:032b}"[::-1], 2)


def _with_crc(body: bytearray) -> bytes:
    body[-4:] = struct.pack("<I", crc32_words(bytes(body[:-4])))
    return bytes(body)


def _check(data: bytes, size: int, kind: str) -> Header:
    if not isinstance(data, bytes | bytearray | memoryview):
        raise WireError(f"{kind} packet must be bytes, got {type(data).__name__}")
    if len(data) != size:
        raise WireError(f"{kind} packet has {len(data)} bytes, expected {size}")
    data = bytes(data)
    stored = struct.unpack_from("<I", data, size - 4)[0]
    computed = crc32_words(data[:-4])
    if stored != computed:
        raise WireError(f"{kind} packet CRC mismatch (stored 0x{stored:08x}, computed 0x{computed:08x})")
    header = Header(*_HEADER.unpack_from(data, 0))
    if header.level_flag != LOW_LEVEL:
        raise WireError(f"{kind} packet levelFlag 0x{header.level_flag:02x} is not low level (0xff)")
    return header


def _to_int16(values: np.ndarray, scale: float, name: str) -> np.ndarray:
    scaled = np.trunc(np.asarray(values, float) * scale)  # the SDK truncates
    if (scaled < _INT16[0]).any() or (scaled > _INT16[1]).any():
        raise WireError(f"{name} does not fit the wire's int16 scaling (x{scale:g}): {values}")
    return scaled.astype(np.int16)


def _require_finite(name: str, values) -> None:
    if not np.isfinite(np.asarray(values, float)).all():
        raise WireError(f"{name} is not finite: {values}")


# --- command -----------------------------------------------------------------------------------------
def encode_command(
    cmd: MotorCommand,
    header: Header | None = None,
    modes: np.ndarray | None = None,
    led: bytes = bytes(12),
    wireless_remote: bytes = bytes(40),
) -> bytes:
    """The 610-byte command packet for ``cmd`` (motors 12–19 stay zero).

    ``modes`` defaults to servo (0x0A) on every used motor.
    """
    for name in ("q_des", "dq_des", "kp", "kd", "tau_ff"):
        _require_finite(f"MotorCommand.{name}", getattr(cmd, name))
    header = header or Header()
    modes = np.full(NUM_JOINTS, MODE_SERVO) if modes is None else np.asarray(modes)
    tau = _to_int16(cmd.tau_ff, TAU_SCALE, "tau_ff")
    kp = _to_int16(cmd.kp, KP_SCALE, "kp")
    kd = _to_int16(cmd.kd, KD_SCALE, "kd")
    body = bytearray(COMMAND_SIZE)
    _HEADER.pack_into(
        body, 0, header.level_flag, header.comm_version, header.robot_id, header.sn, header.band_width
    )
    for i in range(NUM_JOINTS):
        _CMD_MOTOR.pack_into(
            body,
            _CMD_MOTORS_AT + 27 * i,
            int(modes[i]),
            float(cmd.q_des[i]),
            float(cmd.dq_des[i]),
            int(tau[i]),
            int(kp[i]),
            int(kd[i]),
            0,
            0,
            0,
        )
    body[_CMD_LED_AT : _CMD_LED_AT + 12] = bytes(led).ljust(12, b"\0")[:12]
    body[_CMD_REMOTE_AT : _CMD_REMOTE_AT + 40] = bytes(wireless_remote).ljust(40, b"\0")[:40]
    return _with_crc(body)


def decode_command(data: bytes) -> CommandPacket:
    """Parse a command packet; `WireError` says why one is rejected."""
    header = _check(data, COMMAND_SIZE, "command")
    fields = np.array(
        [_CMD_MOTOR.unpack_from(data, _CMD_MOTORS_AT + 27 * i) for i in range(NUM_MOTORS)], float
    )
    packet = CommandPacket(
        header=header,
        mode=fields[:, 0].astype(np.uint8),
        q=fields[:, 1],
        dq=fields[:, 2],
        tau=fields[:, 3] / TAU_SCALE,
        kp=fields[:, 4] / KP_SCALE,
        kd=fields[:, 5] / KD_SCALE,
        led=bytes(data[_CMD_LED_AT : _CMD_LED_AT + 12]),
        wireless_remote=bytes(data[_CMD_REMOTE_AT : _CMD_REMOTE_AT + 40]),
    )
    _require_finite("command q/dq", np.concatenate([packet.q[:NUM_JOINTS], packet.dq[:NUM_JOINTS]]))
    return packet


# --- state ---------------------------------------------------------------------------------------------
def encode_state(
    state: RobotState,
    header: Header | None = None,
    tick_us: int | None = None,
    rpy_rad: np.ndarray | None = None,
    modes: np.ndarray | None = None,
    foot_force_est: np.ndarray | None = None,
    imu_temperature: int = 40,
) -> bytes:
    """The 771-byte state packet of ``state`` (as the A1's motor controller sends it)."""
    for name in ("q", "dq", "tau_est", "quat_wxyz", "gyro_radps", "acc_mps2", "foot_force_n"):
        _require_finite(f"RobotState.{name}", getattr(state, name))
    header = header or Header()
    tick = round(state.t_s * 1e6) if tick_us is None else int(tick_us)
    rpy = np.zeros(3) if rpy_rad is None else np.asarray(rpy_rad, float)
    modes = np.full(NUM_JOINTS, MODE_SERVO) if modes is None else np.asarray(modes)
    tau = _to_int16(state.tau_est, TAU_SCALE, "tau_est")
    foot = _to_int16(state.foot_force_n, 1.0, "foot_force_n")
    foot_est = foot if foot_force_est is None else _to_int16(foot_force_est, 1.0, "foot_force_est")
    body = bytearray(STATE_SIZE)
    _HEADER.pack_into(
        body, 0, header.level_flag, header.comm_version, header.robot_id, header.sn, header.band_width
    )
    _STATE_IMU.pack_into(
        body, _ST_IMU_AT, *state.quat_wxyz, *state.gyro_radps, *state.acc_mps2, *rpy, int(imu_temperature)
    )
    for i in range(NUM_JOINTS):
        _STATE_MOTOR.pack_into(
            body,
            _ST_MOTORS_AT + 32 * i,
            int(modes[i]),
            float(state.q[i]),
            float(state.dq[i]),
            0,
            int(tau[i]),
            float(state.q[i]),
            float(state.dq[i]),
            0,
            35,
            0,
            0,
        )
    struct.pack_into("<4h4hI", body, _ST_FOOT_AT, *foot.tolist(), *foot_est.tolist(), tick & 0xFFFFFFFF)
    return _with_crc(body)


def decode_state(data: bytes) -> StatePacket:
    """Parse a state packet; `WireError` says why one is rejected."""
    header = _check(data, STATE_SIZE, "state")
    imu = _STATE_IMU.unpack_from(data, _ST_IMU_AT)
    motors = np.array(
        [_STATE_MOTOR.unpack_from(data, _ST_MOTORS_AT + 32 * i) for i in range(NUM_MOTORS)], float
    )
    foot = struct.unpack_from("<4h4hI", data, _ST_FOOT_AT)
    packet = StatePacket(
        header=header,
        quat_wxyz=np.array(imu[0:4]),
        gyro_radps=np.array(imu[4:7]),
        acc_mps2=np.array(imu[7:10]),
        rpy_rad=np.array(imu[10:13]),
        imu_temperature=int(imu[13]),
        mode=motors[:, 0].astype(np.uint8),
        q=motors[:, 1],
        dq=motors[:, 2],
        ddq=motors[:, 3],
        tau_est=motors[:, 4] / TAU_SCALE,
        temperature=motors[:, 8].astype(np.int8),
        foot_force=np.array(foot[0:NUM_LEGS], float),
        foot_force_est=np.array(foot[NUM_LEGS : 2 * NUM_LEGS], float),
        tick_us=int(foot[8]),
        wireless_remote=bytes(data[_ST_REMOTE_AT : _ST_REMOTE_AT + 40]),
    )
    _require_finite(
        "state IMU/joints",
        np.concatenate(
            [
                packet.quat_wxyz,
                packet.gyro_radps,
                packet.acc_mps2,
                packet.q[:NUM_JOINTS],
                packet.dq[:NUM_JOINTS],
            ]
        ),
    )
    return packet
