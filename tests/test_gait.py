import math

import numpy as np
import pytest

from semloco.control import GaitParams, GaitSelector, LegMode, SchedulerConfig, Skill, TrotScheduler

# the paper's Fig. 3 / table (SF Hz, SH m, BH m), rounded as printed
PAPER_TABLE = {0.5: (2.8, 0.16, 0.29), 0.8: (3.0, 0.15, 0.28), 1.0: (3.1, 0.14, 0.28), 1.5: (3.5, 0.12, 0.27)}


@pytest.mark.parametrize("speed", sorted(PAPER_TABLE))
def test_selector_reproduces_paper_table(speed):
    g = GaitSelector().gait(speed)
    sf, sh, bh = PAPER_TABLE[speed]
    assert g.stepping_frequency_hz == pytest.approx(sf, abs=0.051)
    assert g.swing_height_m == pytest.approx(sh, abs=0.0051)
    assert g.base_height_m == pytest.approx(bh, abs=0.0051)


def test_selector_is_linear_and_clips_to_anchor_speeds():
    sel = GaitSelector()
    assert sel.gait(0.1) == sel.gait(0.5)
    assert sel.gait(3.0) == sel.gait(1.5)
    g = sel.gait(1.2)
    assert g.stepping_frequency_hz == pytest.approx(2.8 + 0.7 * 0.7)
    assert g.swing_height_m == pytest.approx(0.16 - 0.04 * 0.7)
    assert g.base_height_m == pytest.approx(0.29 - 0.02 * 0.7)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_skill_with_non_finite_values_is_rejected_by_name(bad):
    gait = GaitSelector().gait(1.0)
    with pytest.raises(ValueError, match="forward_speed_mps"):
        Skill(forward_speed_mps=bad, yaw_rate_radps=0.0, gait=gait)
    with pytest.raises(ValueError, match="yaw_rate_radps"):
        Skill(forward_speed_mps=1.0, yaw_rate_radps=bad, gait=gait)
    with pytest.raises(ValueError, match="swing_height_m"):
        GaitParams(3.0, bad, 0.28)
    with pytest.raises(ValueError, match="speed_mps"):
        GaitSelector().gait(bad)


def test_trot_phases_pair_diagonal_legs_half_a_cycle_apart():
    sched = TrotScheduler(initial_phase_rad=0.3)
    fr, fl, rr, rl = sched.phases()
    assert rl == pytest.approx(fr)
    assert fl == pytest.approx(rr)
    assert (fl - fr) % (2 * math.pi) == pytest.approx(math.pi)


def test_trot_phase_advances_by_two_pi_f_dt_and_swing_is_first_half():
    sched = TrotScheduler()
    all_contact = np.ones(4, bool)
    sched.update(0.0025, 3.0, all_contact)
    assert sched.phase_fr_rad == pytest.approx(2 * math.pi * 3.0 * 0.0025)
    stance = TrotScheduler.scheduled_stance(sched.phases())
    np.testing.assert_array_equal(stance, [False, True, True, False])  # FR, RL swing first


def test_scheduler_holds_early_touchdown_as_stance_and_reaches_for_late_ground():
    sched = TrotScheduler()
    f, dt = 2.0, 0.0025
    stance_feet = np.array([False, True, True, False])  # FL/RR stand on their ground
    # swing FR/RL to 80 % of their swing without contact
    for _ in range(int(0.8 * 0.25 / dt)):
        sched.update(dt, f, stance_feet)
    assert sched.modes[0] == LegMode.SWING
    modes = sched.update(dt, f, np.ones(4, bool))
    assert modes[0] == LegMode.EARLY_CONTACT and modes[3] == LegMode.EARLY_CONTACT
    assert modes[1] == LegMode.STANCE and modes[2] == LegMode.STANCE
    # run into FR's stance phase without ever touching: lost contact
    sched = TrotScheduler()
    no_contact = np.zeros(4, bool)
    for _ in range(int(0.27 / dt)):
        modes = sched.update(dt, f, no_contact)
    assert TrotScheduler.scheduled_stance(sched.phases())[0]
    assert modes[0] == LegMode.LOST_CONTACT


def test_a_stance_leg_that_loses_its_ground_is_unloaded_until_it_reads_contact_again():
    f, dt = 2.0, 0.0025
    lost_after_s = SchedulerConfig().contact_lost_after_s
    sched = TrotScheduler()
    stance_feet = np.array([False, True, True, False])
    sched.update(dt, f, stance_feet)
    fl_off = np.array([False, False, True, False])
    quiet_ticks = []
    for k in range(1, 16):
        modes = sched.update(dt, f, fl_off)
        if modes[1] == LegMode.LOST_CONTACT:
            quiet_ticks.append(k)
    # unloaded from the first tick its sensor has been quiet for contact_lost_after_s, on
    quiet_s, first = 0.0, 0
    while quiet_s < lost_after_s:  # the ticks' periods summed as the scheduler sums them
        quiet_s, first = quiet_s + dt, first + 1
    assert quiet_ticks == list(range(first, 16))
    assert modes[2] == LegMode.STANCE
    modes = sched.update(dt, f, stance_feet)
    assert modes[1] == LegMode.STANCE
    # switched off, a leg that touched down stays loaded through its stance
    sched = TrotScheduler(SchedulerConfig(contact_lost_after_s=math.inf))
    sched.update(dt, f, stance_feet)
    for _ in range(40):
        modes = sched.update(dt, f, fl_off)
    assert modes[1] == LegMode.STANCE


def test_an_early_touchdown_that_lifts_off_again_goes_back_to_swing():
    f, dt = 2.0, 0.0025
    sched = TrotScheduler()
    stance_feet = np.array([False, True, True, False])
    for _ in range(int(0.7 * 0.25 / dt)):
        sched.update(dt, f, stance_feet)
    assert sched.update(dt, f, np.ones(4, bool))[0] == LegMode.EARLY_CONTACT
    for _ in range(math.ceil(SchedulerConfig().contact_lost_after_s / dt) + 2):
        modes = sched.update(dt, f, stance_feet)
    assert modes[0] == LegMode.SWING


def test_scheduler_config_refuses_a_non_positive_contact_lost_time():
    with pytest.raises(ValueError, match="contact_lost_after_s"):
        SchedulerConfig(contact_lost_after_s=0.0)


def test_predicted_stance_covers_the_horizon_with_the_trot_pattern():
    sched = TrotScheduler()
    pred = sched.predicted_stance(0.025, 10, 2.0)  # a cycle is 0.5 s: a half is 10 steps
    assert pred.shape == (10, 4)
    np.testing.assert_array_equal(pred[:, 0], pred[:, 3])
    np.testing.assert_array_equal(pred[1:, 0], ~pred[1:, 1])
