import numpy as np
import pytest

from semloco.control import ControllerConfig, GaitSelector, LegMode
from semloco.control.foot_targets import FootPlanner
from semloco.control.stages import MotionTarget, Schedule, TickEstimate

HIPS_B_M = np.array([[0.18, -0.13, 0.0], [0.18, 0.13, 0.0], [-0.18, -0.13, 0.0], [-0.18, 0.13, 0.0]])
FEET_B_M = HIPS_B_M + np.array([0.0, 0.0, -0.28])
SWING, STANCE, LOST = int(LegMode.SWING), int(LegMode.STANCE), int(LegMode.LOST_CONTACT)
DT_S = 0.0025


def _level_estimate() -> TickEstimate:
    eye, up = np.eye(3), np.array([0.0, 0.0, 1.0])
    v = np.array([0.5, 0.0, 0.0])
    return TickEstimate(eye, eye, eye, up, up, -up, 0.3, v, v, v)


def test_a_stance_foot_that_lost_its_ground_reaches_down_from_where_it_was():
    config = ControllerConfig()
    planner = FootPlanner(config, HIPS_B_M)
    planner.reset(FEET_B_M)
    target = MotionTarget.trot(GaitSelector().skill(0.5))
    est = _level_estimate()
    stance = np.array([SWING, STANCE, STANCE, SWING])
    feet = FEET_B_M.copy()
    for k in range(20):  # FL stands while the trunk moves on: its foot drifts back under it
        feet[1, 0] = FEET_B_M[1, 0] - 0.002 * k
        schedule = Schedule(stance, stance == STANCE, np.full(4, 0.05 * k))
        planner.track_events(DT_S, schedule, feet)
        planner.plan(DT_S, est, target, schedule, feet)
    lost = stance.copy()
    lost[1] = LOST
    reach = []
    for _ in range(80):
        schedule = Schedule(lost, lost == STANCE, np.full(4, 0.5))
        planner.track_events(DT_S, schedule, feet)
        reach.append(planner.plan(DT_S, est, target, schedule, feet).position_b_m[1].copy())
    reach = np.array(reach)
    np.testing.assert_allclose(reach[:, :2], np.broadcast_to(feet[1, :2], (80, 2)))
    depth = feet[1, 2] - reach[:, 2]
    assert np.all(np.diff(depth) >= 0.0) and depth[0] > 0.0
    assert depth[-1] == pytest.approx(config.lost_contact_reach_max_m)
