"""Telling a slip from a bump: `SlipWatch` and the fall's recorded cause."""

import numpy as np
import pytest

from semloco.robot.types import PrivilegedState
from semloco.sim.failures import SLIP_LOOKBACK_S, Failure, SlipWatch

UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])
TUMBLING = np.array([np.cos(0.35), np.sin(0.35), 0.0, 0.0])  # rolled by 40°
FEET = np.array([[0.2, 0.13, 0.0], [0.2, -0.13, 0.0], [-0.2, 0.13, 0.0], [-0.2, -0.13, 0.0]])


def truth(feet=FEET, force=(60.0, 0.0, 0.0, 60.0), quat=UPRIGHT) -> PrivilegedState:
    return PrivilegedState(
        base_pos_m=np.array([0.0, 0.0, 0.28]),
        base_quat_wxyz=quat,
        base_lin_vel_world_mps=np.zeros(3),
        base_ang_vel_world_radps=np.zeros(3),
        foot_pos_world_m=np.array(feet, float),
        foot_ground_geoms=("tile", "", "", "tile"),
        trunk_ground_contact=False,
        foot_force_n=np.array(force),
    )


def moved(leg: int, dx_m: float) -> np.ndarray:
    feet = FEET.copy()
    feet[leg, 0] += dx_m
    return feet


def test_a_loaded_foot_sliding_before_a_fall_makes_it_a_slip_for_half_a_second():
    watch = SlipWatch()
    watch.sample(truth(), 1.00)
    watch.sample(truth(moved(0, 0.04)), 1.05)  # 0.8 m/s under 60 N
    assert watch.cause(1.05) == "slip"
    assert watch.cause(1.05 + SLIP_LOOKBACK_S) == "slip"
    assert watch.cause(1.06 + SLIP_LOOKBACK_S) == "bump"


@pytest.mark.parametrize(
    "second",
    [
        truth(moved(0, 0.01)),  # a planted foot rolling (0.2 m/s)
        truth(moved(1, 0.08)),  # a swing foot brushing past (no load)
        truth(moved(0, 0.08), quat=TUMBLING),  # feet sliding while the trunk already tumbles
    ],
    ids=["rolling", "unloaded", "tumbling"],
)
def test_rolling_scuffing_or_tumbling_feet_are_no_slip(second):
    watch = SlipWatch()
    watch.sample(truth(), 1.00)
    watch.sample(second, 1.05)
    assert watch.cause(1.05) == "bump" and watch.last_slide_s is None


def test_samples_across_a_put_back_are_not_compared():
    watch = SlipWatch()
    watch.sample(truth(), 1.00)
    watch.reset()
    watch.sample(truth(moved(0, 0.3)), 1.05)
    assert watch.cause(1.05) == "bump"


def test_only_a_fall_has_a_cause_and_it_survives_json():
    fall = Failure("fall", "trunk tipped over", 8.0, t_s=2.0, terrain="rock", cause="slip")
    assert Failure.from_json(fall.to_json()) == fall
    assert "cause" not in Failure("stuck", "gained 0.1 m in 6 s", 3.0).to_json()
    with pytest.raises(ValueError, match="cause"):
        Failure("stuck", "gained 0.1 m in 6 s", 3.0, cause="slip")
    with pytest.raises(ValueError, match="cause"):
        Failure("fall", "trunk tipped over", 3.0, cause="trip")
