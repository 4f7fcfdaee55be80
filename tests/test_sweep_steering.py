"""Who steers a sweep trial: the operator on the true pose, or nobody."""

from types import SimpleNamespace

import numpy as np
import pytest

from semloco.bench.runner import spec_fields
from semloco.bench.sweep import SweepRun, _steered


def _env_with_robot_at(y_m: float, yaw_rad: float = 0.0):
    quat = np.array([np.cos(yaw_rad / 2), 0.0, 0.0, np.sin(yaw_rad / 2)])
    state = SimpleNamespace(base_pos_m=np.array([5.0, y_m, 0.3]), base_quat_wxyz=quat)
    return SimpleNamespace(robot=SimpleNamespace(privileged_state=lambda: state))


def test_the_operator_turns_a_robot_left_of_the_centre_line_back_to_the_right():
    action = np.array([0.5, 0.0], np.float32)
    steered = _steered(SweepRun("rock", 0.5, 0), action, _env_with_robot_at(1.0))
    assert steered[0] == pytest.approx(0.5)
    assert steered[1] < 0.0  # clockwise, toward y = 0
    assert action[1] == 0.0  # the trial's command is left as it was


def test_the_operator_turns_a_robot_headed_off_the_line_back_onto_it():
    steered = _steered(SweepRun("rock", 0.5, 0), np.array([0.5, 0.0]), _env_with_robot_at(0.0, -0.3))
    assert steered[1] > 0.0


def test_a_trial_nobody_steers_keeps_its_zero_yaw_rate():
    action = np.array([0.5, 0.0], np.float32)
    run = SweepRun("rock", 0.5, 0, steering="none")
    assert _steered(run, action, _env_with_robot_at(1.0, 0.3)).tolist() == [0.5, 0.0]


def test_who_steers_is_part_of_a_trials_stored_key():
    steered, unsteered = SweepRun("rock", 0.5, 0), SweepRun("rock", 0.5, 0, steering="none")
    assert spec_fields(steered)["steering"] == "operator"
    assert spec_fields(unsteered)["steering"] == "none"


def test_an_unknown_steering_is_refused_by_name():
    with pytest.raises(ValueError, match="steering must be one of"):
        SweepRun("rock", 0.5, 0, steering="joystick")
