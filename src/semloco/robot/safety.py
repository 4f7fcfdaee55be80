"""Command safety layer: clamp what the controller asks for to what the A1 can safely do."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from semloco.jit import kernel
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
    n = limits.joint_lower_rad.shape
    fields = (cmd.q_des, cmd.dq_des, cmd.kp, cmd.kd, cmd.tau_ff)
    if not all(isinstance(v, np.ndarray) and v.shape == n for v in fields):
        got = {
            k: v.shape if isinstance(v, np.ndarray) else type(v).__name__
            for k, v in zip(_FIELDS, fields, strict=True)
        }
        raise UnsafeCommandError(f"MotorCommand fields must be numpy arrays of shape {n}, got {got}")
    q_des, kp, kd, tau_ff, safe = _clamped(
        cmd.q_des, cmd.dq_des, cmd.kp, cmd.kd, cmd.tau_ff, limits.joint_lower_rad, limits.joint_upper_rad,
        float(limits.kp_max), float(limits.kd_max), float(limits.torque_limit_nm),
    )  # fmt: skip
    if not safe:
        _raise_unsafe(cmd)
    return MotorCommand(q_des=q_des, dq_des=cmd.dq_des.copy(), kp=kp, kd=kd, tau_ff=tau_ff)


_FIELDS = ("q_des", "dq_des", "kp", "kd", "tau_ff")


def _raise_unsafe(cmd: MotorCommand) -> None:
    fields = (cmd.q_des, cmd.dq_des, cmd.kp, cmd.kd, cmd.tau_ff)
    for name, value in zip(_FIELDS, fields, strict=True):
        bad = np.flatnonzero(~np.isfinite(value))
        if bad.size:
            raise UnsafeCommandError(f"MotorCommand.{name} is not finite at joints {bad.tolist()}")
    raise UnsafeCommandError("MotorCommand gains kp and kd must be non-negative")


@kernel
def _clamped(q_des, dq_des, kp, kd, tau_ff, lower, upper, kp_max, kd_max, torque_limit):
    """`clamp_command`'s arithmetic, and whether every field is finite and the gains ≥ 0."""
    n = q_des.shape[0]
    q, kp_out, kd_out, tau = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    safe = True
    for j in range(n):
        values = (q_des[j], dq_des[j], kp[j], kd[j], tau_ff[j])
        for value in values:  # the stop sentinels are finite
            safe = safe and math.isfinite(value)
        safe = safe and kp[j] >= 0 and kd[j] >= 0
        position_loop = kp[j] > 0 and q_des[j] != a1.POS_STOP_F
        q[j] = min(max(q_des[j], lower[j]), upper[j]) if position_loop else q_des[j]
        kp_out[j] = min(kp[j], kp_max)
        kd_out[j] = min(kd[j], kd_max)
        tau[j] = min(max(tau_ff[j], -torque_limit), torque_limit)
    return q, kp_out, kd_out, tau, safe


def effective_targets(cmd: MotorCommand) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gains and targets with the stop sentinels applied: a stopped loop gets a zero gain.

    Returns ``(q_des, dq_des, kp, kd)`` ready for the motor law.
    """
    return sentinels_applied(cmd.q_des, cmd.dq_des, cmd.kp, cmd.kd)


@kernel
def sentinels_applied(q_des, dq_des, kp, kd):
    """`effective_targets` on the four arrays (a kernel other kernels call)."""
    n = q_des.shape[0]
    q, dq, kp_out, kd_out = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for j in range(n):
        q_stop, dq_stop = q_des[j] == a1.POS_STOP_F, dq_des[j] == a1.VEL_STOP_F
        q[j], kp_out[j] = (0.0, 0.0) if q_stop else (q_des[j], kp[j])
        dq[j], kd_out[j] = (0.0, 0.0) if dq_stop else (dq_des[j], kd[j])
    return q, dq, kp_out, kd_out
