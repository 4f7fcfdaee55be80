"""`FootPlanner`: the foot-target stage of a tick, and the per-leg memory it needs.

A swinging leg follows the lift-off → apex → Raibert-landing curve (`swing_point`); a leg
that found no ground where it should stand (`LegMode.LOST_CONTACT`) keeps reaching down
below its planned landing; a loaded leg holds the stance reference, where a non-slipping
foot would be. All in the base frame.
"""

from __future__ import annotations

import numpy as np

from semloco.control.controller_config import ControllerConfig
from semloco.control.gait import LegMode
from semloco.control.geometry import yaw_cross
from semloco.control.stages import FootTargets, MotionTarget, Schedule, TickEstimate
from semloco.control.swing import raibert_landing, swing_point
from semloco.robot.a1 import NUM_LEGS


class FootPlanner:
    """Foot targets of every leg, tick by tick.

    Parameters
    ----------
    config : the controller's settings (swing, touchdown and lost-contact fields).
    hip_neutral_b_m : (4, 3) each leg's hip, offset sideways to the foot's plane (base frame).

    Attributes
    ----------
    lift_off_b_m : (4, 3) where each foot left the ground last.
    landing_b_m : (4, 3) where each swinging foot is planned to land.
    p_ref_b_m : (4, 3) stance reference of each foot.
    lost_for_s : (4,) how long each leg has been in `LegMode.LOST_CONTACT`.
    prev_modes : (4,) last tick's `LegMode` values.
    """

    def __init__(self, config: ControllerConfig, hip_neutral_b_m: np.ndarray):
        self.config = config
        self.hip_neutral_b_m = hip_neutral_b_m
        self.lift_off_b_m = np.zeros((NUM_LEGS, 3))
        self.landing_b_m = np.zeros((NUM_LEGS, 3))
        self.p_ref_b_m = np.zeros((NUM_LEGS, 3))
        self.lost_for_s = np.zeros(NUM_LEGS)
        self.prev_modes = np.full(NUM_LEGS, LegMode.STANCE)

    def reset(self, feet_b_m: np.ndarray) -> None:
        """Start with every foot standing where it is."""
        self.lost_for_s[:] = 0.0
        self.lift_off_b_m[:] = feet_b_m
        self.landing_b_m[:] = feet_b_m
        self.p_ref_b_m[:] = feet_b_m
        self.prev_modes[:] = LegMode.STANCE

    def track_events(self, dt_s: float, schedule: Schedule, feet_b_m: np.ndarray) -> None:
        """Record lift-off positions, reset stance references at touchdown, time lost contact."""
        modes, loaded = schedule.modes, schedule.loaded
        prev = self.prev_modes
        was_loaded = (prev == _STANCE) | (prev == _EARLY)
        lifted = ~loaded & was_loaded & (modes == _SWING)
        touched = loaded & ~was_loaded
        self.lift_off_b_m[lifted] = feet_b_m[lifted]
        self.p_ref_b_m[touched] = feet_b_m[touched]
        lost = modes == _LOST
        self.lost_for_s[lost & (prev != _LOST)] = 0.0
        self.lost_for_s[lost] += dt_s
        self.prev_modes = modes

    def plan(
        self, dt_s: float, est: TickEstimate, target: MotionTarget, schedule: Schedule, feet_b_m: np.ndarray
    ) -> FootTargets:
        """This tick's foot targets; updates the planned landings and the stance references."""
        out = FootTargets(np.empty((NUM_LEGS, 3)), np.empty((NUM_LEGS, 3)))
        loaded = schedule.loaded
        if not loaded.all():
            self._airborne(est, target, schedule, out)
        p_ref, ref_vel = self._stance_reference(dt_s, est.up_b, target, feet_b_m)
        self.p_ref_b_m[loaded] = p_ref[loaded]
        out.position_b_m[loaded] = p_ref[loaded]
        out.velocity_b_mps[loaded] = ref_vel[loaded]
        return out

    def _airborne(
        self, est: TickEstimate, target: MotionTarget, schedule: Schedule, out: FootTargets
    ) -> None:
        """Swing curves towards the Raibert landing; lost legs reach down below theirs."""
        cfg = self.config
        airborne = ~schedule.loaded
        stance_duration = 0.5 / target.stepping_frequency_hz
        v_des, yaw_rate, height_des = target.velocity_mps, target.yaw_rate_radps, target.base_height_m
        neutral = self.hip_neutral_b_m[airborne] + (height_des - cfg.foot_radius_m) * est.gravity_b
        landing = raibert_landing(
            neutral, est.v_base_mps, v_des, yaw_rate, stance_duration, height_des, cfg.raibert_feedback_gain
        )
        # onto the ground plane, a little below it so the foot lands firmly in time
        plane = est.height_m - cfg.foot_radius_m + cfg.touchdown_depth_m
        landing += np.outer(-plane - landing @ est.up_b, est.up_b)
        swinging = schedule.modes[airborne] == _SWING
        legs = np.flatnonzero(airborne)
        swing_legs, lost_legs = legs[swinging], legs[~swinging]
        self.landing_b_m[swing_legs] = landing[swinging]
        ground_vel = -(v_des + yaw_cross(yaw_rate, landing[swinging]))
        for k, leg in enumerate(swing_legs):
            out.position_b_m[leg], out.velocity_b_mps[leg] = swing_point(
                self.lift_off_b_m[leg],
                self.landing_b_m[leg],
                target.swing_height_m,
                est.up_b,
                schedule.progress[leg],
                stance_duration,
                ground_vel[k],
                cfg.swing_vertical_speed_mps,
            )
        if lost_legs.size:  # LOST_CONTACT: keep reaching down below the planned landing
            reach = np.minimum(
                cfg.lost_contact_reach_mps * self.lost_for_s[lost_legs], cfg.lost_contact_reach_max_m
            )
            out.position_b_m[lost_legs] = self.landing_b_m[lost_legs] - np.outer(reach, est.up_b)
            out.velocity_b_mps[lost_legs] = -cfg.lost_contact_reach_mps * est.up_b

    def _stance_reference(
        self, dt_s: float, up_b: np.ndarray, target: MotionTarget, feet_b_m: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Stance reference of every leg and its velocity: where a non-slipping foot would be,
        ``p_ref ← p_ref − v̄ Δt``, along the ground only (the height belongs to the MPC)."""
        ref_vel = -(target.velocity_mps + yaw_cross(target.yaw_rate_radps, self.p_ref_b_m))
        ref_vel -= np.outer(ref_vel @ up_b, up_b)
        p_ref = self.p_ref_b_m + ref_vel * dt_s
        p_ref += np.outer((feet_b_m - p_ref) @ up_b, up_b)
        return p_ref, ref_vel


_SWING, _STANCE, _EARLY, _LOST = (
    int(m) for m in (LegMode.SWING, LegMode.STANCE, LegMode.EARLY_CONTACT, LegMode.LOST_CONTACT)
)
