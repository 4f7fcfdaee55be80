"""The real A1 over UDP: the low-level wire codec (`wire`)."""

from semloco.robot.udp.wire import (
    CommandPacket,
    StatePacket,
    WireError,
    crc32_words,
    decode_command,
    decode_state,
    encode_command,
    encode_state,
)

__all__ = [
    "CommandPacket",
    "StatePacket",
    "WireError",
    "crc32_words",
    "decode_command",
    "decode_state",
    "encode_command",
    "encode_state",
]
