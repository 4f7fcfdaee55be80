"""Deprecated alias: the UDP emulator is `semloco.sim.udp_emulator` (it is a simulation)."""

from __future__ import annotations

import warnings
from typing import Any

_MOVED = ("A1Emulator", "Faults")


def __getattr__(name: str) -> Any:
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warnings.warn(
        f"semloco.robot.udp.emulator.{name} moved to semloco.sim.udp_emulator.{name}",
        DeprecationWarning,
        stacklevel=2,
    )
    from semloco.sim import udp_emulator  # upward on purpose: the alias points where it moved

    return getattr(udp_emulator, name)
