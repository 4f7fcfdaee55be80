"""`FootPlanner`: the foot-target stage of a tick, and the per-leg memory it needs.

A swinging leg follows the lift-off → apex → Raibert-landing curve (`swing_point`); a leg
that found no ground where it should stand (`LegMode.LOST_CONTACT`) keeps reaching down
below its planned landing (or, having stood and lost its ground, below where it lost it); a
loaded leg holds the stance reference, where a non-slipping foot would be. All in the base
frame.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from semloco.control.controller_config import ControllerConfig
from semloco.control.gait import LegMode, is_loaded
from semloco.control.stages import FootTargets, MotionTarget, Schedule, TickEstimate
from semloco.control.swing import STANDARD_GRAVITY_MPS2, raibert_foothold, swing_kernel
from semloco.jit import kernel
from semloco.robot.a1 import NUM_LEGS


class FootMemory(NamedTuple):
    """What `FootPlanner` keeps of each leg from tick to tick (base frame; the kernels update
    the arrays in place).

    Attributes
    ----------
    hip_neutral_b_m : (4, 3) each leg's hip, offset sideways to the foot's plane.
    lift_off_b_m : (4, 3) where each foot left the ground last.
    landing_b_m : (4, 3) where each swinging foot is planned to land.
    p_ref_b_m : (4, 3) stance reference of each foot.
    lost_for_s : (4,) how long each leg has been in `LegMode.LOST_CONTACT`.
    """

    hip_neutral_b_m: np.ndarray
    lift_off_b_m: np.ndarray
    landing_b_m: np.ndarray
    p_ref_b_m: np.ndarray
    lost_for_s: np.ndarray


class _SwingSettings(NamedTuple):
    """This tick's numbers of the foot targets (`FootPlanner.plan` makes them)."""

    stance_s: float  # stance duration: half a gait cycle
    yaw_rate_radps: float  # commanded turning rate
    swing_height_m: float  # apex of the swing curve above the landing
    raibert_gain: float  # k √(h/g) of the capture-point feedback
    landing_plane_m: float  # landings go this far below the base along the ground normal
    neutral_depth_m: float  # the neutral foothold's depth below the hip, along gravity
    reach_mps: float  # how fast a foot that found no ground keeps reaching down
    reach_max_m: float  # and how far
    vertical_speed_mps: float  # speed at which a swing foot leaves and meets the ground


class FootPlanner:
    """Foot targets of every leg, tick by tick.

    Parameters
    ----------
    config : the controller's settings (swing, touchdown and lost-contact fields).
    hip_neutral_b_m : (4, 3) each leg's hip, offset sideways to the foot's plane (base frame).

    Attributes
    ----------
    memory : what the planner keeps of each leg (`FootMemory`); its fields are also
        attributes of the planner (``lift_off_b_m``, ``landing_b_m``, ...).
    prev_modes : (4,) last tick's `LegMode` values.
    """

    def __init__(self, config: ControllerConfig, hip_neutral_b_m: np.ndarray):
        self.config = config
        legs = np.zeros((3, NUM_LEGS, 3))
        self.memory = FootMemory(np.array(hip_neutral_b_m, float), *legs, np.zeros(NUM_LEGS))
        self._memory_fields = tuple(self.memory)  # as the kernels take it (`semloco.jit`)
        self.prev_modes = np.full(NUM_LEGS, LegMode.STANCE)

    @property
    def hip_neutral_b_m(self) -> np.ndarray:
        return self.memory.hip_neutral_b_m

    @property
    def lift_off_b_m(self) -> np.ndarray:
        return self.memory.lift_off_b_m

    @property
    def landing_b_m(self) -> np.ndarray:
        return self.memory.landing_b_m

    @property
    def p_ref_b_m(self) -> np.ndarray:
        return self.memory.p_ref_b_m

    @property
    def lost_for_s(self) -> np.ndarray:
        return self.memory.lost_for_s

    def reset(self, feet_b_m: np.ndarray) -> None:
        """Start with every foot standing where it is."""
        self.lost_for_s[:] = 0.0
        self.lift_off_b_m[:] = feet_b_m
        self.landing_b_m[:] = feet_b_m
        self.p_ref_b_m[:] = feet_b_m
        self.prev_modes[:] = LegMode.STANCE

    def track_events(self, dt_s: float, schedule: Schedule, feet_b_m: np.ndarray) -> None:
        """Record lift-off positions, reset stance references at touchdown, time lost contact."""
        _track_events(
            float(dt_s), schedule.modes, schedule.loaded, feet_b_m, self.prev_modes, self._memory_fields
        )
        self.prev_modes = schedule.modes

    def plan(
        self, dt_s: float, est: TickEstimate, target: MotionTarget, schedule: Schedule, feet_b_m: np.ndarray
    ) -> FootTargets:
        """This tick's foot targets; updates the planned landings and the stance references."""
        cfg = self.config
        height_des = target.base_height_m
        settings = _SwingSettings(
            stance_s=0.5 / target.stepping_frequency_hz,
            yaw_rate_radps=target.yaw_rate_radps,
            swing_height_m=target.swing_height_m,
            raibert_gain=cfg.raibert_feedback_gain * math.sqrt(height_des / STANDARD_GRAVITY_MPS2),
            # onto the ground plane, a little below it so the foot lands firmly in time
            landing_plane_m=est.height_m - cfg.foot_radius_m + cfg.touchdown_depth_m,
            neutral_depth_m=height_des - cfg.foot_radius_m,
            reach_mps=cfg.lost_contact_reach_mps,
            reach_max_m=cfg.lost_contact_reach_max_m,
            vertical_speed_mps=cfg.swing_vertical_speed_mps,
        )
        targets = _foot_targets(
            float(dt_s), tuple(settings), target.velocity_mps, tuple(est), tuple(schedule), feet_b_m,
            self._memory_fields,
        )  # fmt: skip
        return FootTargets(targets[0], targets[1])


@kernel
def _track_events(dt_s, modes, loaded, feet, prev_modes, memory) -> None:
    """`FootPlanner.track_events` on its memory, in place: ``modes`` and ``loaded`` are this
    tick's (`Schedule`), ``prev_modes`` the last tick's."""
    memory = FootMemory(*memory)
    for leg in range(modes.shape[0]):
        was_loaded = is_loaded(prev_modes[leg])
        if not loaded[leg] and was_loaded and modes[leg] == _SWING:
            memory.lift_off_b_m[leg] = feet[leg]
        if loaded[leg] and not was_loaded:
            memory.p_ref_b_m[leg] = feet[leg]
        if modes[leg] == _LOST:
            if prev_modes[leg] != _LOST:
                memory.lost_for_s[leg] = 0.0
            if was_loaded:  # a stance foot that lost its ground reaches down from where it is
                memory.landing_b_m[leg] = feet[leg]
            memory.lost_for_s[leg] += dt_s


@kernel
def _foot_targets(dt_s, settings, v_des, est, schedule, feet, memory) -> np.ndarray:
    """`FootPlanner.plan`: the targets (4, 3) and their velocities, stacked (2, 4, 3); updates
    the planned landings and the stance references in ``memory``."""
    settings, est = _SwingSettings(*settings), TickEstimate(*est)
    schedule, memory = Schedule(*schedule), FootMemory(*memory)
    stance_s, yaw_rate, swing_h = settings.stance_s, settings.yaw_rate_radps, settings.swing_height_m
    gain, plane, depth = settings.raibert_gain, settings.landing_plane_m, settings.neutral_depth_m
    reach_mps, reach_max = settings.reach_mps, settings.reach_max_m
    up, v_base, gravity = est.up_b, est.v_base_mps, est.gravity_b
    modes, loaded, progress = schedule.modes, schedule.loaded, schedule.progress
    hip_neutral, lift_off, landing = memory.hip_neutral_b_m, memory.lift_off_b_m, memory.landing_b_m
    p_ref, lost_for_s = memory.p_ref_b_m, memory.lost_for_s
    legs = modes.shape[0]
    targets = np.empty((2, legs, 3))
    pos, vel = targets[0], targets[1]
    u0, u1, u2 = up[0], up[1], up[2]
    for leg in range(legs):
        if loaded[leg]:
            # where a non-slipping foot would be, p_ref ← p_ref − v̄ Δt, along the ground only
            # (the height belongs to the MPC)
            p0, p1, p2 = p_ref[leg, 0], p_ref[leg, 1], p_ref[leg, 2]
            r0, r1, r2 = -(v_des[0] + -yaw_rate * p1), -(v_des[1] + yaw_rate * p0), -(v_des[2] + 0.0)
            along = r0 * u0 + r1 * u1 + r2 * u2
            r0, r1, r2 = r0 - along * u0, r1 - along * u1, r2 - along * u2
            p0, p1, p2 = p0 + r0 * dt_s, p1 + r1 * dt_s, p2 + r2 * dt_s
            along = (feet[leg, 0] - p0) * u0 + (feet[leg, 1] - p1) * u1 + (feet[leg, 2] - p2) * u2
            pos[leg, 0], pos[leg, 1], pos[leg, 2] = p0 + along * u0, p1 + along * u1, p2 + along * u2
            vel[leg, 0], vel[leg, 1], vel[leg, 2] = r0, r1, r2
            p_ref[leg] = pos[leg]
        elif modes[leg] != _SWING:  # LOST_CONTACT: keep reaching down below the planned landing
            reach = min(reach_mps * lost_for_s[leg], reach_max)
            for i in range(3):
                pos[leg, i] = landing[leg, i] - reach * up[i]
                vel[leg, i] = -reach_mps * up[i]
        else:  # swing towards the Raibert landing, dropped onto the ground plane
            neutral = np.empty(3)
            for i in range(3):
                neutral[i] = hip_neutral[leg, i] + depth * gravity[i]
            land = raibert_foothold(neutral, v_base, v_des, yaw_rate, stance_s, gain)
            drop = -plane - (land[0] * u0 + land[1] * u1 + land[2] * u2)
            for i in range(3):
                land[i] = land[i] + drop * up[i]
            landing[leg] = land
            ground_vel = np.empty(3)
            ground_vel[0] = -(v_des[0] + -yaw_rate * land[1])
            ground_vel[1] = -(v_des[1] + yaw_rate * land[0])
            ground_vel[2] = -(v_des[2] + 0.0)
            p, v = swing_kernel(
                lift_off[leg],
                land,
                swing_h,
                up,
                progress[leg],
                stance_s,
                ground_vel,
                settings.vertical_speed_mps,
            )
            pos[leg] = p
            vel[leg] = v
    return targets


_SWING, _LOST = int(LegMode.SWING), int(LegMode.LOST_CONTACT)
