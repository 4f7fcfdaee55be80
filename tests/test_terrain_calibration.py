"""The calibrated terrain still separates skills the way the paper's Fig. 6 does (slow-marked).

Each case walks real sweep trials (`semloco.bench.sweep`: the class's course, its calibration
seeds, the default A1 profile) and checks the verdict the calibration gave them, so a change to
the robot, the controller or the terrain that moves a threshold shows here. Rock is checked as
a pair of fall-rate cells (long courses, the robot put back after every failure): falls are
rare events, and a handful of 15 m trials decides nothing about a rate of a few per 100 m.
`.ci/run` runs these; `make test` leaves them out (about 3 minutes on two cores).
"""

import pytest

from semloco.bench.sweep import SweepRun, run_distance_trial, run_trial
from semloco.control import GaitSelector

pytestmark = pytest.mark.slow

TRIALS = 3
ROCK_COURSE_M = 60.0  # per cell, over the trials


def _walk(terrain: str, speed_mps: float, swing_height_m: float | None = None) -> list[str | None]:
    runs = [SweepRun(terrain, speed_mps, k, swing_height_m) for k in range(TRIALS)]
    return [run_trial(run).failure for run in runs]


def _failures(terrain: str, speed_mps: float, distance_m: float) -> int:
    per_trial_m = distance_m / TRIALS
    runs = [SweepRun(terrain, speed_mps, k, distance_m=per_trial_m) for k in range(TRIALS)]
    return sum(len(run_distance_trial(run).failure_kinds) for run in runs)


def test_rock_fails_more_often_at_one_and_a_half_metres_per_second_than_at_half():
    # the steered long-course sweep with the slip gate: 0.62 failures per 100 m at 0.5 m/s,
    # 8.3 at 1.5 m/s (docs/failures.md, "The slip gate, steered")
    slow = _failures("rock", 0.5, ROCK_COURSE_M)
    fast = _failures("rock", 1.5, ROCK_COURSE_M)
    assert fast >= 3
    assert fast > slow


def test_deep_grass_traps_the_one_metre_per_second_swing_but_not_the_slow_one():
    medium_gait_sh = GaitSelector().gait(1.0).swing_height_m  # 0.14 m; the 0.5 m/s gait swings 0.16 m
    assert _walk("deep_grass", 0.5) == [None] * TRIALS
    low = _walk("deep_grass", 0.5, swing_height_m=medium_gait_sh)
    assert sum(f is not None for f in low) >= 2
