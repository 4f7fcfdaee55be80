import numpy as np

from semloco.control import ControllerConfig, GaitSelector, LegMode
from semloco.control.foot_targets import FootPlanner
from semloco.control.stages import MotionTarget, Schedule, TickEstimate

HIPS_B_M = np.array([[0.18, -0.13, 0.0], [0.18, 0.13, 0.0], [-0.18, -0.13, 0.0], [-0.18, 0.13, 0.0]])
FEET_B_M = HIPS_B_M + np.array([0.0, 0.0, -0.28])
SWING, STANCE = int(LegMode.SWING), int(LegMode.STANCE)


def _level_estimate() -> TickEstimate:
    eye, up = np.eye(3), np.array([0.0, 0.0, 1.0])
    v = np.array([0.5, 0.0, 0.0])
    return TickEstimate(eye, eye, eye, up, up, -up, 0.3, v, v, v)


def _swing_apexes(config: ControllerConfig, touch_at: float | None) -> np.ndarray:
    """FR's target height through one swing (FR and RL swing; FR's sensor reads contact at
    progress ``touch_at``)."""
    planner = FootPlanner(config, HIPS_B_M)
    planner.reset(FEET_B_M)
    target = MotionTarget.trot(GaitSelector().skill(0.5))
    modes = np.array([SWING, STANCE, STANCE, SWING])
    loaded = modes == STANCE
    heights = []
    for progress in np.linspace(0.0, 0.95, 40):
        schedule = Schedule(modes, loaded, np.full(4, progress))
        contact = loaded.copy()
        contact[0] = touch_at is not None and abs(progress - touch_at) < 0.02
        planner.track_events(0.0025, schedule, FEET_B_M, contact)
        heights.append(planner.plan(0.0025, _level_estimate(), target, schedule, FEET_B_M).position_b_m[0, 2])
    return np.array(heights)


def test_a_swing_stopped_by_the_ground_rises_for_the_rest_of_the_swing():
    config = ControllerConfig()
    clear = _swing_apexes(config, None)
    stubbed = _swing_apexes(config, 0.4)
    progress = np.linspace(0.0, 0.95, 40)
    np.testing.assert_allclose(stubbed[progress < 0.38], clear[progress < 0.38])
    assert np.all(stubbed[progress > 0.42] > clear[progress > 0.42])
    assert np.max(stubbed - clear) <= config.stub_lift_m + 1e-9


def test_a_touch_right_after_lift_off_or_late_in_the_swing_is_no_stub():
    config = ControllerConfig()
    clear = _swing_apexes(config, None)
    np.testing.assert_allclose(_swing_apexes(config, 0.1), clear)  # the load just left
    np.testing.assert_allclose(_swing_apexes(config, 0.8), clear)  # a touchdown: the scheduler's
    np.testing.assert_allclose(_swing_apexes(ControllerConfig(stub_lift_m=0.0), 0.4), clear)
