"""`StateEstimator`: the estimate stage of a tick, which feeds the ground and velocity filters
(`semloco.control.estimation`) from the tick's measurement and schedule."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from semloco.control.estimation import (
    STANCE_RELEASE,
    STANCE_SETTLE,
    GroundEstimator,
    GroundFilter,
    VelocityEstimator,
    ground_frame,
    ground_update,
    trust_at,
    velocity_update,
)
from semloco.control.gait import LegMode
from semloco.control.stages import Schedule, Sensed, TickEstimate
from semloco.jit import kernel


class StateEstimator:
    """The estimate stage of a tick: ground plane and velocity from measured contacts only.

    Parameters
    ----------
    ground, velocity : the filters it feeds (their state is the estimator's state).
    foot_radius_m : foot sphere radius, between the foot centre and the ground.
    """

    def __init__(self, ground: GroundEstimator, velocity: VelocityEstimator, foot_radius_m: float):
        self.ground = ground
        self.velocity = velocity
        self.foot_radius_m = foot_radius_m

    def update(self, dt_s: float, sensed: Sensed, schedule: Schedule, walking: bool) -> TickEstimate:
        """Advance both filters by one tick; ``walking`` weighs stance feet by their progress."""
        state = sensed.state
        measured = (
            sensed.R_wb, sensed.feet_b_m, sensed.foot_jacobians6_b, sensed.contact,
            state.dq, state.gyro_radps, state.acc_mps2,
        )  # fmt: skip
        rows, height = _estimate(
            float(dt_s), walking, self.foot_radius_m, measured, tuple(schedule),
            self.ground.filter_fields(), self.velocity.filter_fields(),
        )  # fmt: skip
        est = TickEstimate(
            R_wb=sensed.R_wb,
            R_wg=rows[_R_WG],
            R_gb=rows[_R_GB],
            up_world=rows[_UP_WORLD],
            up_b=rows[_UP_B],
            gravity_b=rows[_GRAVITY_B],
            height_m=height,
            v_world_mps=rows[_V_WORLD],
            v_base_mps=rows[_V_BASE],
            v_ground_mps=rows[_V_GROUND],
        )
        self.ground.up_world = est.up_world
        self.velocity.filtered_world = est.v_world_mps
        return est


class _Measured(NamedTuple):
    """What a tick's estimate reads of the measurement and the leg kinematics."""

    R_wb: np.ndarray  # (3, 3) base attitude
    feet_b_m: np.ndarray  # (4, 3) foot centres, base frame
    foot_jacobians6_b: np.ndarray  # (4, 6, 3) foot twist per joint velocity
    contact: np.ndarray  # (4,) bool, foot force above the contact threshold
    dq: np.ndarray  # (12,) joint velocities
    gyro_radps: np.ndarray  # (3,)
    acc_mps2: np.ndarray  # (3,)


# rows of the (12, 3) array `_estimate` returns: the TickEstimate's frames and vectors
_R_WG, _R_GB = slice(0, 3), slice(3, 6)
_UP_B, _V_BASE, _V_GROUND, _UP_WORLD, _V_WORLD, _GRAVITY_B = 6, 7, 8, 9, 10, 11


@kernel
def _estimate(dt_s, walking, radius, measured, schedule, ground, velocity) -> tuple[np.ndarray, float]:
    """`StateEstimator.update`: the estimate's frames and vectors as the rows of one (12, 3)
    array (`_R_WG` and following), and the height. Feet count as support where the schedule
    loads them and they touch."""
    m, schedule, ground = _Measured(*measured), Schedule(*schedule), GroundFilter(*ground)
    R_wb, feet = m.R_wb, m.feet_b_m
    legs = feet.shape[0]
    support = np.empty(legs, np.bool_)
    for leg in range(legs):
        support[leg] = schedule.loaded[leg] and m.contact[leg]
    rows = np.empty((12, 3))
    up_world = rows[_UP_WORLD]
    up_world[:] = ground_update(ground, R_wb, feet, support)
    R_wg = rows[_R_WG]
    R_wg[:] = ground_frame(up_world, R_wb)
    up_b = rows[_UP_B]
    for i in range(3):
        up_b[i] = R_wb[0, i] * up_world[0] + R_wb[1, i] * up_world[1] + R_wb[2, i] * up_world[2]
        rows[_GRAVITY_B, i] = -R_wb[2, i]
    trust = np.zeros(legs)
    for leg in range(legs):
        if walking:
            if support[leg] and schedule.modes[leg] == _STANCE:
                trust[leg] = trust_at(schedule.progress[leg], STANCE_SETTLE, STANCE_RELEASE)
        elif support[leg]:
            trust[leg] = 1.0
    contact_vel = _contact_velocities(m, up_b, radius)
    v_world = rows[_V_WORLD]
    v_world[:] = velocity_update(velocity, dt_s, R_wb, m.acc_mps2, m.gyro_radps, feet, contact_vel, trust)
    total, count, all_total = 0.0, 0, 0.0
    for leg in range(legs):
        h = feet[leg, 0] * up_b[0] + feet[leg, 1] * up_b[1] + feet[leg, 2] * up_b[2]
        all_total += h
        if support[leg]:
            total += h
            count += 1
    height = radius - (total / count if count else all_total / legs)
    R_gb = rows[_R_GB]
    for i in range(3):
        for j in range(3):
            R_gb[i, j] = R_wg[0, i] * R_wb[0, j] + R_wg[1, i] * R_wb[1, j] + R_wg[2, i] * R_wb[2, j]
        rows[_V_BASE, i] = R_wb[0, i] * v_world[0] + R_wb[1, i] * v_world[1] + R_wb[2, i] * v_world[2]
        rows[_V_GROUND, i] = R_wg[0, i] * v_world[0] + R_wg[1, i] * v_world[1] + R_wg[2, i] * v_world[2]
    return rows, height


@kernel
def _contact_velocities(m, up_b, radius) -> np.ndarray:
    """Each foot's contact-point velocity relative to the trunk (4, 3), base frame.

    A rolling foot sphere's centre moves although its contact point does not:
    v_contact = v_centre + ω_foot × (−r·up), so the rolling part is taken out.
    """
    jac6, dq, gyro = m.foot_jacobians6_b, m.dq, m.gyro_radps
    c0, c1, c2 = radius * up_b[0], radius * up_b[1], radius * up_b[2]
    legs = jac6.shape[0]
    contact_vel = np.empty((legs, 3))
    for leg in range(legs):
        twist = np.zeros(6)  # the foot's (v, ω) relative to the trunk
        for row in range(6):
            for j in range(3):
                twist[row] += jac6[leg, row, j] * dq[3 * leg + j]
        w0, w1, w2 = gyro[0] + twist[3], gyro[1] + twist[4], gyro[2] + twist[5]
        contact_vel[leg, 0] = twist[0] - (w1 * c2 - w2 * c1)
        contact_vel[leg, 1] = twist[1] - (w2 * c0 - w0 * c2)
        contact_vel[leg, 2] = twist[2] - (w0 * c1 - w1 * c0)
    return contact_vel


_STANCE = int(LegMode.STANCE)
