import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from semloco.robot import MotorCommand, RobotState
from semloco.robot.udp import (
    WireError,
    crc32_words,
    decode_command,
    decode_state,
    encode_command,
    encode_state,
)
from semloco.robot.udp.wire import COMMAND_SIZE, STATE_SIZE, Header


def crc_reference(data: bytes) -> int:
    """Bit by bit, straight from the definition (poly 0x04C11DB7, init ~0, MSB-first words)."""
    crc = 0xFFFFFFFF
    for i in range(len(data) // 4):
        word = struct.unpack_from("<I", data, 4 * i)[0]
        for bit in range(31, -1, -1):
            top = (crc >> 31) ^ ((word >> bit) & 1)
            crc = ((crc << 1) & 0xFFFFFFFF) ^ (0x04C11DB7 if top else 0)
    return crc


def test_crc_matches_the_bitwise_definition():
    rng = np.random.default_rng(0)
    for n in (4, 8, 604, 606, 764, 767):
        data = rng.integers(0, 256, n, dtype=np.uint8).tobytes()
        assert crc32_words(data) == crc_reference(data)
    assert crc32_words(b"\x00\x00\x00\x00") == crc_reference(b"\x00\x00\x00\x00")


def _command():
    return MotorCommand(
        q_des=np.linspace(-1, 1, 12),
        dq_des=np.linspace(-2, 2, 12),
        kp=np.full(12, 20.0),
        kd=np.full(12, 1.5),
        tau_ff=np.linspace(-30, 30, 12),
    )


def test_command_golden_offsets():
    cmd = _command()
    data = encode_command(cmd, Header(sn=0x01020304, robot_id=7, comm_version=3, band_width=0x3A))
    assert len(data) == COMMAND_SIZE == 610
    assert data[0] == 0xFF and struct.unpack_from("<H", data, 1)[0] == 3
    assert struct.unpack_from("<H", data, 3)[0] == 7 and struct.unpack_from("<I", data, 5)[0] == 0x01020304
    assert data[9] == 0x3A
    for i in range(12):
        at = 10 + 27 * i
        assert data[at] == 0x0A
        assert struct.unpack_from("<f", data, at + 1)[0] == pytest.approx(cmd.q_des[i], abs=1e-7)
        assert struct.unpack_from("<f", data, at + 5)[0] == pytest.approx(cmd.dq_des[i], abs=1e-7)
        assert struct.unpack_from("<h", data, at + 9)[0] == int(cmd.tau_ff[i] * 256)  # truncation
        assert struct.unpack_from("<h", data, at + 11)[0] == 20 * 32
        assert struct.unpack_from("<h", data, at + 13)[0] == 24  # 1.5 × 16
        assert data[at + 15 : at + 27] == bytes(12)
    assert data[10 + 27 * 12 : 550] == bytes(27 * 8)  # motors 12–19 unused
    assert struct.unpack_from("<I", data, 606)[0] == crc_reference(data[:606])


def test_state_golden_offsets():
    s = RobotState(
        t_s=1.25,
        q=np.linspace(0, 1, 12),
        dq=np.linspace(-1, 0, 12),
        tau_est=np.full(12, 2.5),
        quat_wxyz=np.array([0.9, 0.1, 0.2, 0.3]),
        gyro_radps=np.array([0.1, 0.2, 0.3]),
        acc_mps2=np.array([0.0, 0.5, 9.8]),
        foot_force_n=np.array([10.0, 20.0, 30.0, 40.0]),
    )
    data = encode_state(s)
    assert len(data) == STATE_SIZE == 771 and data[0] == 0xFF
    assert struct.unpack_from("<4f", data, 10) == pytest.approx((0.9, 0.1, 0.2, 0.3))
    assert struct.unpack_from("<3f", data, 26) == pytest.approx((0.1, 0.2, 0.3))
    assert struct.unpack_from("<3f", data, 38) == pytest.approx((0.0, 0.5, 9.8))
    for i in range(12):
        at = 63 + 32 * i
        assert struct.unpack_from("<f", data, at + 1)[0] == pytest.approx(s.q[i])
        assert struct.unpack_from("<f", data, at + 5)[0] == pytest.approx(s.dq[i])
        assert struct.unpack_from("<h", data, at + 11)[0] == 640
    assert struct.unpack_from("<4h", data, 703) == (10, 20, 30, 40)
    assert struct.unpack_from("<I", data, 719)[0] == 1_250_000
    assert struct.unpack_from("<I", data, 767)[0] == crc_reference(data[:767])


finite = st.floats(-30, 30, allow_nan=False, width=32)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(finite, min_size=12, max_size=12),
    st.lists(finite, min_size=12, max_size=12),
    st.lists(st.floats(0, 300, width=32), min_size=12, max_size=12),
    st.lists(st.floats(0, 20, width=32), min_size=12, max_size=12),
    st.integers(0, 2**32 - 1),
)
def test_command_round_trips_every_field(q, tau, kp, kd, sn):
    cmd = MotorCommand(
        q_des=np.array(q), dq_des=-np.array(q), kp=np.array(kp), kd=np.array(kd), tau_ff=np.array(tau)
    )
    p = decode_command(encode_command(cmd, Header(sn=sn)))
    assert p.header.sn == sn
    np.testing.assert_allclose(p.q[:12], cmd.q_des, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(p.dq[:12], cmd.dq_des, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(p.tau[:12], cmd.tau_ff, atol=1 / 256)  # int16 quantisation
    np.testing.assert_allclose(p.kp[:12], cmd.kp, atol=1 / 32)
    np.testing.assert_allclose(p.kd[:12], cmd.kd, atol=1 / 16)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(finite, min_size=12, max_size=12),
    st.lists(st.floats(0, 500, width=32), min_size=4, max_size=4),
    st.integers(0, 2**32 - 1),
)
def test_state_round_trips_every_field(q, feet, tick):
    s = RobotState(
        t_s=0.0,
        q=np.array(q),
        dq=np.array(q) * 0.5,
        tau_est=np.array(q),
        quat_wxyz=np.array([1, 0, 0, 0.0]),
        gyro_radps=np.array([0.1, -0.2, 0.3]),
        acc_mps2=np.array([0, 0, 9.81]),
        foot_force_n=np.array(feet),
    )
    p = decode_state(encode_state(s, tick_us=tick))
    assert p.tick_us == tick
    r = p.to_robot_state()
    np.testing.assert_allclose(r.q, s.q, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(r.tau_est, s.tau_est, atol=1 / 256)
    np.testing.assert_allclose(r.foot_force_n, np.trunc(s.foot_force_n))
    np.testing.assert_allclose(r.gyro_radps, s.gyro_radps, rtol=1e-6)


def test_bad_packets_raise_wire_error_with_the_reason():
    good = encode_command(_command())
    with pytest.raises(WireError, match="609 bytes"):
        decode_command(good[:-1])
    flipped = bytearray(good)
    flipped[100] ^= 0x10
    with pytest.raises(WireError, match="CRC"):
        decode_command(bytes(flipped))
    with pytest.raises(WireError, match="levelFlag"):
        decode_command(encode_command(_command(), Header(level_flag=0x00)))
    bad = _command()
    bad.q_des[3] = np.nan
    with pytest.raises(WireError, match="not finite"):
        encode_command(bad)
    with pytest.raises(WireError, match="int16"):
        encode_command(MotorCommand(kp=np.full(12, 5000.0)))
    with pytest.raises(WireError, match="expected 771"):
        decode_state(good)


def test_random_garbage_is_always_rejected_cleanly():
    rng = np.random.default_rng(1)
    for _ in range(2000):
        n = int(rng.choice([0, 1, 609, 610, 611, 770, 771, 772, 1500]))
        data = rng.integers(0, 256, n, dtype=np.uint8).tobytes()
        for decode in (decode_command, decode_state):
            with pytest.raises(WireError):
                decode(data)
