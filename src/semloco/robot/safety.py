"""Command safety layer: clamp what the controller asks for to what the A1 can safely do."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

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
    fields, bounds = command_fields(cmd, limits)
    clamped, safe = clamped_rows(fields, bounds)
    if not safe:
        raise_unsafe(cmd)
    return MotorCommand(
        q_des=clamped[0], dq_des=cmd.dq_des.copy(), kp=clamped[1], kd=clamped[2], tau_ff=clamped[3]
    )


def command_fields(cmd: MotorCommand, limits: SafetyLimits) -> tuple[tuple, tuple]:
    """``cmd``'s arrays and ``limits``, as `clamped_rows` takes them.

    Raises
    ------
    UnsafeCommandError
        If a field is not a numpy array of the joints' shape.
    """
    n = limits.joint_lower_rad.shape
    fields = q_des, dq_des, kp, kd, tau_ff = (cmd.q_des, cmd.dq_des, cmd.kp, cmd.kd, cmd.tau_ff)
    arrays = type(q_des) is type(dq_des) is type(kp) is type(kd) is type(tau_ff) is np.ndarray
    if not arrays or (q_des.shape, dq_des.shape, kp.shape, kd.shape, tau_ff.shape) != (n,) * 5:
        got = {
            k: v.shape if isinstance(v, np.ndarray) else type(v).__name__
            for k, v in zip(_FIELDS, fields, strict=True)
        }
        raise UnsafeCommandError(f"MotorCommand fields must be numpy arrays of shape {n}, got {got}")
    bounds = (
        limits.joint_lower_rad, limits.joint_upper_rad,
        float(limits.kp_max), float(limits.kd_max), float(limits.torque_limit_nm),
    )  # fmt: skip
    return fields, bounds


_FIELDS = ("q_des", "dq_des", "kp", "kd", "tau_ff")


class _Command(NamedTuple):
    """A `MotorCommand`'s arrays, as the kernels take them."""

    q_des: np.ndarray
    dq_des: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    tau_ff: np.ndarray


class _Bounds(NamedTuple):
    """`SafetyLimits`, as the kernels take them."""

    joint_lower_rad: np.ndarray
    joint_upper_rad: np.ndarray
    kp_max: float
    kd_max: float
    torque_limit_nm: float


def raise_unsafe(cmd: MotorCommand) -> None:
    """Raise the `UnsafeCommandError` that names what is wrong with ``cmd`` (a non-finite
    field or a negative gain), after `clamped_rows` found it unsafe."""
    fields = (cmd.q_des, cmd.dq_des, cmd.kp, cmd.kd, cmd.tau_ff)
    for name, value in zip(_FIELDS, fields, strict=True):
        bad = np.flatnonzero(~np.isfinite(value))
        if bad.size:
            raise UnsafeCommandError(f"MotorCommand.{name} is not finite at joints {bad.tolist()}")
    raise UnsafeCommandError("MotorCommand gains kp and kd must be non-negative")


@kernel
def clamped_rows(command, bounds) -> tuple[np.ndarray, bool]:
    """`clamp_command`'s arithmetic: the clamped ``q_des``, ``kp``, ``kd`` and ``tau_ff`` as
    the rows of one (4, n) array, and whether every field is finite and the gains ≥ 0."""
    c, b = _Command(*command), _Bounds(*bounds)
    n = c.q_des.shape[0]
    out = np.empty((4, n))
    safe = True
    for j in range(n):
        values = (c.q_des[j], c.dq_des[j], c.kp[j], c.kd[j], c.tau_ff[j])
        for value in values:  # the stop sentinels are finite
            safe = safe and math.isfinite(value)
        safe = safe and c.kp[j] >= 0 and c.kd[j] >= 0
        position_loop = c.kp[j] > 0 and c.q_des[j] != a1.POS_STOP_F
        q = c.q_des[j]
        out[0, j] = min(max(q, b.joint_lower_rad[j]), b.joint_upper_rad[j]) if position_loop else q
        out[1, j] = min(c.kp[j], b.kp_max)
        out[2, j] = min(c.kd[j], b.kd_max)
        out[3, j] = min(max(c.tau_ff[j], -b.torque_limit_nm), b.torque_limit_nm)
    return out, safe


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
