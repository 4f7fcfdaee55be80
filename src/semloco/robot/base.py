"""The `Robot` protocol: what the controller and the env need from any A1 backend."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from semloco.robot.types import MotorCommand, RobotState


@runtime_checkable
class Robot(Protocol):
    """An A1 that takes `MotorCommand`s and reports `RobotState`s.

    Implemented by `semloco.robot.MujocoRobot` (simulation) and by the UDP client for the
    real robot. ``control_dt_s`` is the period at which ``apply`` is meant to be called.
    """

    control_dt_s: float

    def read_state(self) -> RobotState:
        """The latest measurement."""
        ...

    def apply(self, cmd: MotorCommand) -> None:
        """Execute ``cmd`` for one control period (blocking until it has been applied)."""
        ...
