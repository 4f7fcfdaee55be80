"""The env's spaces and action checks, shared by the simulated and the real-robot env."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from semloco.control.gait import GaitParams, GaitSelector, Skill
from semloco.robot import a1
from semloco.robot.types import PROPRIO_DIM, PROPRIO_FIELDS, RobotState

ACTION_MODES = ("speed", "skill", "motor")


def observation_space(width: int, height: int) -> spaces.Dict:
    """``image`` (H, W, 3) uint8 and ``proprio`` (38,) float32."""
    return spaces.Dict(
        {
            "image": spaces.Box(0, 255, (height, width, 3), np.uint8),
            "proprio": spaces.Box(-np.inf, np.inf, (PROPRIO_DIM,), np.float32),
        }
    )


def action_space(action_mode: str) -> spaces.Space:
    """The action space of ``"speed"``, ``"skill"`` or ``"motor"`` mode."""
    if action_mode == "speed":
        return spaces.Box(np.array([0.0, -1.0], np.float32), np.array([2.0, 1.0], np.float32))
    if action_mode == "skill":
        return spaces.Box(
            np.array([0.0, -1.0, 0.5, 0.02, 0.18], np.float32),
            np.array([2.0, 1.0, 6.0, 0.25, 0.34], np.float32),
        )
    if action_mode == "motor":
        return spaces.Dict(
            {
                "q_des": spaces.Box(
                    a1.JOINT_LOWER_RAD.astype(np.float32), a1.JOINT_UPPER_RAD.astype(np.float32)
                ),
                "dq_des": spaces.Box(-a1.VELOCITY_LIMIT_RADPS, a1.VELOCITY_LIMIT_RADPS, (12,), np.float32),
                "kp": spaces.Box(0.0, 300.0, (12,), np.float32),
                "kd": spaces.Box(0.0, 20.0, (12,), np.float32),
                "tau_ff": spaces.Box(-a1.TORQUE_LIMIT_NM, a1.TORQUE_LIMIT_NM, (12,), np.float32),
            }
        )
    raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")


def proprio_of(state: RobotState) -> np.ndarray:
    """q, q̇, IMU quaternion, gyro, accelerometer, foot forces as one float32 vector."""
    return np.concatenate([getattr(state, name) for name in PROPRIO_FIELDS]).astype(np.float32)


def skill_from_action(action_mode: str, action, selector: GaitSelector) -> Skill:
    """The `Skill` a ``"speed"`` (speed, yaw rate; gait from ``selector``) or ``"skill"``
    (speed, yaw rate, SF, SH, BH) action asks for."""
    a = np.asarray(action, float)
    if action_mode == "speed":
        return selector.skill(float(a[0]), float(a[1]))
    return Skill(float(a[0]), float(a[1]), GaitParams(float(a[2]), float(a[3]), float(a[4])))


_SHAPES = {"speed": ((2,), "[speed, yaw rate]"), "skill": ((5,), "[speed, yaw rate, SF, SH, BH]")}


def _mode_hint(action_mode: str, value: np.ndarray) -> str:
    """Which action mode takes an action of ``value``'s shape, when another one does."""
    for mode, (shape, layout) in _SHAPES.items():
        if mode != action_mode and value.shape == shape:
            return (
                f": a {shape} action {layout} is for action_mode={mode!r} "
                f"(this env has action_mode={action_mode!r}; build it with action_mode={mode!r})"
            )
    return ""


def check_action(space: spaces.Space, action_mode: str, action) -> None:
    """Raise `ValueError` naming the problem with an action (shape, non-finite, out of range)."""
    if action_mode == "motor":
        if not isinstance(action, dict) or set(action) != set(space.spaces):
            raise ValueError(f"motor action must be a dict with keys {sorted(space.spaces)}")
        items = [(k, np.asarray(action[k], float), space[k]) for k in space.spaces]
    else:
        items = [("action", np.asarray(action, float), space)]
    for name, value, box in items:
        if value.shape != box.shape:
            raise ValueError(
                f"{name} must have shape {box.shape}, got {value.shape}{_mode_hint(action_mode, value)}"
            )
        if not np.isfinite(value).all():
            raise ValueError(f"{name} is not finite: {value}")
        low, high = box.low.astype(float), box.high.astype(float)
        out = np.flatnonzero((value < low - 1e-6) | (value > high + 1e-6))
        if out.size:
            raise ValueError(
                f"{name} outside the action space at index {out.tolist()}: "
                f"{value[out].tolist()} not within [{low[out].tolist()}, {high[out].tolist()}]"
            )
