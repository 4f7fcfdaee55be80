"""Command safety layer: clamp what the controller asks for to what the A1 can safely do."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from semloco.robot import a1
from semloco.robot.types import MotorCommand


class UnsafeCommandError(ValueError):
    """A motor command holds values that cannot be made safe (NaN, inf, negative gains)."""


@dataclass(frozen=True)
class SafetyLimits:
    """Limits the safety layer enforces (A1 defaults).

    Attributes
    ----------
    joint_lower_rad, joint_upper_rad : (12,) joint position limits for ``q_des``.
    torque_limit_nm : bound on ``|tau_ff|`` (the motor itself also clips the total).
    kp_max, kd_max : upper bounds on the gains.
    """

    joint_lower_rad: np.ndarray = field(default_factory=lambda: a1.JOINT_LOWER_RAD.copy())
    joint_upper_rad: np.ndarray = field(default_factory=lambda: a1.JOINT_UPPER_RAD.copy())
    torque_limit_nm: float = a1.TORQUE_LIMIT_NM
    kp_max: float = 300.0
    kd_max: float = 20.0


def clamp_command(cmd: MotorCommand, limits: SafetyLimits) -> MotorCommand:
    """Return a copy of ``cmd`` clamped to ``limits``.

    ``q_des`` is clipped into the joint limits except on joints whose position loop is off
    (``kp == 0`` or ``q_des`` is the ``PosStopF`` sentinel), ``tau_ff`` into the torque limit,
    and the gains into ``[0, kp_max]`` / ``[0, kd_max]``.

    Raises
    ------
    UnsafeCommandError
        If any field is non-finite or a gain is negative.
    """
    fields = (cmd.q_des, cmd.dq_des, cmd.kp, cmd.kd, cmd.tau_ff)
    # one finite sum is cheaper than five element-wise checks; a NaN or inf anywhere shows in
    # it (the stop sentinels are finite; a sum that merely overflowed finds nothing below)
    if not math.isfinite(sum(float(value.sum()) for value in fields)):
        for name, value in zip(("q_des", "dq_des", "kp", "kd", "tau_ff"), fields, strict=True):
            bad = np.flatnonzero(~np.isfinite(value))
            if bad.size:
                raise UnsafeCommandError(f"MotorCommand.{name} is not finite at joints {bad.tolist()}")
    q_stop = cmd.q_des == a1.POS_STOP_F
    if min(cmd.kp.min(), cmd.kd.min()) < 0:
        raise UnsafeCommandError("MotorCommand gains kp and kd must be non-negative")
    position_loop = (cmd.kp > 0) & ~q_stop
    clipped = np.minimum(np.maximum(cmd.q_des, limits.joint_lower_rad), limits.joint_upper_rad)
    q_des = np.where(position_loop, clipped, cmd.q_des)
    return MotorCommand(
        q_des=q_des,
        dq_des=cmd.dq_des.copy(),
        kp=np.minimum(cmd.kp, limits.kp_max),
        kd=np.minimum(cmd.kd, limits.kd_max),
        tau_ff=np.minimum(np.maximum(cmd.tau_ff, -limits.torque_limit_nm), limits.torque_limit_nm),
    )


def effective_targets(cmd: MotorCommand) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gains and targets with the stop sentinels applied: a stopped loop gets a zero gain.

    Returns ``(q_des, dq_des, kp, kd)`` ready for the motor law.
    """
    q_stop = cmd.q_des == a1.POS_STOP_F
    dq_stop = cmd.dq_des == a1.VEL_STOP_F
    kp = np.where(q_stop, 0.0, cmd.kp)
    kd = np.where(dq_stop, 0.0, cmd.kd)
    return np.where(q_stop, 0.0, cmd.q_des), np.where(dq_stop, 0.0, cmd.dq_des), kp, kd
