"""`FootPlanner`: the foot-target stage of a tick, and the per-leg memory it needs.

A swinging leg follows the lift-off → apex → Raibert-landing curve (`swing_point`); a leg
that found no ground where it should stand (`LegMode.LOST_CONTACT`) keeps reaching down
below its planned landing; a loaded leg holds the stance reference, where a non-slipping
foot would be. All in the base frame.
"""

from __future__ import annotations

import math

import numpy as np

from semloco.control.controller_config import ControllerConfig
from semloco.control.gait import LegMode
from semloco.control.stages import FootTargets, MotionTarget, Schedule, TickEstimate
from semloco.control.swing import STANDARD_GRAVITY_MPS2, raibert_floats, swing_floats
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
        """This tick's foot targets; updates the planned landings and the stance references.

        Worked on Python floats leg by leg: numpy costs ~1 µs per call on 3-vectors.
        """
        pos: list[list[float]] = [[]] * NUM_LEGS
        vel: list[list[float]] = [[]] * NUM_LEGS
        loaded = schedule.loaded.tolist()
        up = est.up_b.tolist()
        if not all(loaded):
            self._airborne(est, target, schedule, up, pos, vel)
        v0, v1, v2 = target.velocity_mps.tolist()
        yaw_rate = target.yaw_rate_radps
        u0, u1, u2 = up
        p_refs, feet = self.p_ref_b_m.tolist(), feet_b_m.tolist()
        for leg in range(NUM_LEGS):
            if not loaded[leg]:
                continue
            # where a non-slipping foot would be, p_ref ← p_ref − v̄ Δt, along the ground only
            # (the height belongs to the MPC)
            p0, p1, p2 = p_refs[leg]
            r0, r1, r2 = -(v0 + -yaw_rate * p1), -(v1 + yaw_rate * p0), -(v2 + 0.0)
            along = r0 * u0 + r1 * u1 + r2 * u2
            r0, r1, r2 = r0 - along * u0, r1 - along * u1, r2 - along * u2
            p0, p1, p2 = p0 + r0 * dt_s, p1 + r1 * dt_s, p2 + r2 * dt_s
            f0, f1, f2 = feet[leg]
            along = (f0 - p0) * u0 + (f1 - p1) * u1 + (f2 - p2) * u2
            pos[leg] = [p0 + along * u0, p1 + along * u1, p2 + along * u2]
            vel[leg] = [r0, r1, r2]
            self.p_ref_b_m[leg] = pos[leg]
        return FootTargets(np.array(pos), np.array(vel))

    def _airborne(
        self,
        est: TickEstimate,
        target: MotionTarget,
        schedule: Schedule,
        up: list[float],
        pos: list[list[float]],
        vel: list[list[float]],
    ) -> None:
        """Swing curves towards the Raibert landing; lost legs reach down below theirs."""
        cfg = self.config
        stance_duration = 0.5 / target.stepping_frequency_hz
        v_des, yaw_rate, height_des = (
            target.velocity_mps.tolist(),
            target.yaw_rate_radps,
            target.base_height_m,
        )
        gain = cfg.raibert_feedback_gain * math.sqrt(height_des / STANDARD_GRAVITY_MPS2)
        v_base, gravity = est.v_base_mps.tolist(), est.gravity_b.tolist()
        depth = height_des - cfg.foot_radius_m
        # onto the ground plane, a little below it so the foot lands firmly in time
        plane = est.height_m - cfg.foot_radius_m + cfg.touchdown_depth_m
        modes, loaded, progress = (
            schedule.modes.tolist(),
            schedule.loaded.tolist(),
            schedule.progress.tolist(),
        )
        for leg in range(NUM_LEGS):
            if loaded[leg]:
                continue
            if modes[leg] != _SWING:  # LOST_CONTACT: keep reaching down below the planned landing
                reach = min(
                    cfg.lost_contact_reach_mps * float(self.lost_for_s[leg]), cfg.lost_contact_reach_max_m
                )
                pos[leg] = [p - reach * u for p, u in zip(self.landing_b_m[leg].tolist(), up, strict=True)]
                vel[leg] = [-cfg.lost_contact_reach_mps * u for u in up]
                continue
            neutral = [
                h + depth * g for h, g in zip(self.hip_neutral_b_m[leg].tolist(), gravity, strict=True)
            ]
            landing = raibert_floats(neutral, v_base, v_des, yaw_rate, stance_duration, gain)
            drop = -plane - (landing[0] * up[0] + landing[1] * up[1] + landing[2] * up[2])
            landing = [p + drop * u for p, u in zip(landing, up, strict=True)]
            self.landing_b_m[leg] = landing
            ground_vel = [
                -(v_des[0] + -yaw_rate * landing[1]),
                -(v_des[1] + yaw_rate * landing[0]),
                -(v_des[2] + 0.0),
            ]
            pos[leg], vel[leg] = swing_floats(
                self.lift_off_b_m[leg].tolist(),
                landing,
                target.swing_height_m,
                up,
                progress[leg],
                stance_duration,
                ground_vel,
                cfg.swing_vertical_speed_mps,
            )


_SWING, _STANCE, _EARLY, _LOST = (
    int(m) for m in (LegMode.SWING, LegMode.STANCE, LegMode.EARLY_CONTACT, LegMode.LOST_CONTACT)
)
