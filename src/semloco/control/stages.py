"""The values one locomotion tick hands from stage to stage.

    sense ─► schedule ─► estimate ─► references ─► foot targets ─► stance QP ─► command
    Sensed   Schedule,   TickEstimate              FootTargets      MpcSolution   MotorCommand
             MotionTarget

Frames: w world, b base, g the yaw-aligned ground frame (z along the ground normal, x along
the heading). Each value is made once per tick and only read after that; the state that
lasts from tick to tick stays in the stages' objects (`LocomotionController` lists them).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from semloco.control.gait import Skill
from semloco.robot.types import RobotState


class Sensed(NamedTuple):
    """This tick's measurement and the leg kinematics at its joint angles.

    Attributes
    ----------
    state : the measured `RobotState`.
    R_wb : (3, 3) base attitude from the IMU quaternion.
    feet_b_m : (4, 3) foot centres in the base frame.
    leg_jacobians_b : (4, 3, 3) foot velocity per joint velocity of each leg, base frame.
    foot_jacobians6_b : (4, 6, 3) the same for the foot's twist (linear rows, then angular).
    contact : (4,) bool, foot force above `SchedulerConfig.contact_force_n`.
    """

    state: RobotState
    R_wb: np.ndarray
    feet_b_m: np.ndarray
    leg_jacobians_b: np.ndarray
    foot_jacobians6_b: np.ndarray
    contact: np.ndarray


class Schedule(NamedTuple):
    """This tick's contact schedule.

    Attributes
    ----------
    modes : (4,) `LegMode` value of each leg.
    loaded : (4,) bool, stance or early contact: the legs the MPC loads.
    progress : (4,) progress in ``[0, 1)`` through each leg's current swing or stance half.
    """

    modes: np.ndarray
    loaded: np.ndarray
    progress: np.ndarray


class MotionTarget(NamedTuple):
    """What this tick aims at: a skill's trot, or balance on four legs.

    Attributes
    ----------
    walking : True under a skill.
    velocity_mps : (3,) desired base velocity in the ground frame, ``(forward, 0, 0)``.
    yaw_rate_radps : desired turning rate.
    base_height_m : desired trunk height above the ground.
    stepping_frequency_hz : trot frequency (1 Hz when balancing, where no leg swings).
    swing_height_m : apex of the swing curve above the landing (0 when balancing).
    """

    walking: bool
    velocity_mps: np.ndarray
    yaw_rate_radps: float
    base_height_m: float
    stepping_frequency_hz: float
    swing_height_m: float

    @classmethod
    def trot(cls, skill: Skill) -> MotionTarget:
        """The target of walking under ``skill``."""
        return cls(
            walking=True,
            velocity_mps=np.array([skill.forward_speed_mps, 0.0, 0.0]),
            yaw_rate_radps=skill.yaw_rate_radps,
            base_height_m=skill.gait.base_height_m,
            stepping_frequency_hz=skill.gait.stepping_frequency_hz,
            swing_height_m=skill.gait.swing_height_m,
        )

    @classmethod
    def balance(cls, base_height_m: float) -> MotionTarget:
        """The target of standing still on four legs at ``base_height_m``."""
        return cls(
            walking=False,
            velocity_mps=np.zeros(3),
            yaw_rate_radps=0.0,
            base_height_m=base_height_m,
            stepping_frequency_hz=1.0,
            swing_height_m=0.0,
        )


class TickEstimate(NamedTuple):
    """One tick's state estimate, from measured contacts only.

    Attributes
    ----------
    R_wb, R_wg, R_gb : (3, 3) rotations between the world, base and ground frames.
    up_world, up_b : (3,) ground normal in the world and in the base frame.
    gravity_b : (3,) unit gravity direction in the base frame.
    height_m : trunk height above the estimated ground plane.
    v_world_mps, v_base_mps, v_ground_mps : (3,) base velocity in the three frames.
    """

    R_wb: np.ndarray
    R_wg: np.ndarray
    R_gb: np.ndarray
    up_world: np.ndarray
    up_b: np.ndarray
    gravity_b: np.ndarray
    height_m: float
    v_world_mps: np.ndarray
    v_base_mps: np.ndarray
    v_ground_mps: np.ndarray


class FootTargets(NamedTuple):
    """Where each foot should be this tick, and how fast it should move (base frame).

    Attributes
    ----------
    position_b_m : (4, 3) foot targets: the swing curve, reaching down, or the stance reference.
    velocity_b_mps : (4, 3) their velocities.
    """

    position_b_m: np.ndarray
    velocity_b_mps: np.ndarray
