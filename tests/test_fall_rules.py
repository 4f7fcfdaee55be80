"""The fall rule set (`semloco.bench.fall_rules`) on constructed timelines: for every rule one
case that triggers it and one, just short of its criterion, that does not; then the root cause's
precedence, its look-back window and standing conditions."""

import dataclasses
import math

import numpy as np
import pytest

from semloco.bench import fall_rules as R  # noqa: N812 (R: the rule set, as in the formulas)
from semloco.control.gait import TROT_OFFSETS_RAD

DT = 0.0025
N = 800  # 2 s
FR, FL = 0, 1


def quiet(**changes) -> R.Timeline:
    """A steady 1 m/s trot at 3 Hz on flat ground, nothing wrong: stance feet planted at 60 N,
    swing feet in the air, the estimate exact, motors at 5 N·m, the MPC solved."""
    t = np.arange(N) * DT
    phase = (2 * math.pi * 3.0 * t[:, None] + TROT_OFFSETS_RAD) % (2 * math.pi)
    stance = phase >= math.pi
    foot_speed = np.where(stance, 0.0, 2.0)
    feet = np.zeros((N, 4, 3))
    feet[:, :, 0] = np.cumsum(foot_speed, axis=0) * DT
    force = np.where(stance, 60.0, 0.0)
    mpc = np.zeros((N, 4, 3))
    mpc[..., 2] = force
    fields = dict(
        kind="fall", reason="trunk tipped over", terrain="rock", failure_t_s=float(t[-1]), put_backs=0,
        placed_t_s=0.0, dt_s=DT, t_s=t, tilt_deg=np.full(N, 2.0), trunk_contact=np.zeros(N, bool),
        height_m=np.full(N, 0.28), height_est_m=np.full(N, 0.28),
        v_true_mps=np.tile([1.0, 0.0, 0.0], (N, 1)), v_est_mps=np.tile([1.0, 0.0, 0.0], (N, 1)),
        attitude_error_deg=np.full(N, 0.5), controlled=np.ones(N, bool),
        leg_mode=np.where(stance, 1, 0), phase_rad=phase, foot_force_n=force, sensed_force_n=force.copy(),
        wall_force_n=np.zeros((N, 4)), squeeze_n=np.zeros((N, 4)), slip_mps=foot_speed, foot_pos_m=feet,
        drag_force_n=np.zeros((N, 4)), drag_caught=np.zeros((N, 4), bool), tau_nm=np.full((N, 12), 5.0),
        tau_limit_nm=np.full((N, 12), 33.5), mpc_found=np.ones(N), mpc_variables=np.full(N, 30.0),
        mpc_force_n=mpc,
        skill=np.tile([1.0, 0.0, 3.0, 0.14, 0.28], (N, 1)),
    )  # fmt: skip
    return R.Timeline(**{**fields, **changes})


def copy(tl: R.Timeline, **arrays) -> R.Timeline:
    return dataclasses.replace(tl, **arrays)


def rows_where(mask: np.ndarray, after_s: float = 1.2) -> np.ndarray:
    """The rows of the first run of ``mask`` starting after ``after_s``."""
    start = int(after_s / DT)
    idx = np.flatnonzero(mask[start:]) + start
    run_end = np.flatnonzero(np.diff(idx) > 1)
    return idx[: run_end[0] + 1] if run_end.size else idx


def fr_swing(lo: float, hi: float) -> np.ndarray:
    tl = quiet()
    p = tl.swing_progress[:, FR]
    return rows_where(~tl.scheduled_stance[:, FR] & (p >= lo) & (p <= hi))


def fr_stance() -> np.ndarray:
    return rows_where(quiet().scheduled_stance[:, FR])


def test_a_quiet_walk_triggers_no_rule():
    diagnosis = R.diagnose(quiet())
    assert diagnosis.hits == () and diagnosis.cause == R.UNEXPLAINED


# --- one triggering case and one near miss per rule ---------------------------------------------
def _put_back(since_s: float, put_backs: int = 1):
    tl = quiet()
    return copy(tl, put_backs=put_backs, placed_t_s=tl.failure_t_s - since_s)


def _held(force_n: float, in_swing: bool = True):
    tl = quiet()
    rows = fr_swing(0.05, 0.5)[:12] if in_swing else fr_stance()[:12]
    wall = tl.wall_force_n.copy()
    wall[rows, FR] = force_n
    return copy(tl, wall_force_n=wall)


def _drift(extra_mps: float):
    tl = quiet()
    v = tl.v_est_mps.copy()
    v[-160:, 0] += extra_mps  # the last 0.4 s
    return copy(tl, v_est_mps=v)


def _tilted_imu(error_deg: float):
    tl = quiet()
    err = tl.attitude_error_deg.copy()
    err[-120:] = error_deg
    return copy(tl, attitude_error_deg=err)


def _missed(sensed_n: float):
    tl = quiet()
    rows = fr_stance()[:12]
    mode, sensed = tl.leg_mode.copy(), tl.sensed_force_n.copy()
    mode[rows, FR] = 3  # lost contact: reaching down, though the foot is on the ground
    sensed[rows, FR] = sensed_n
    return copy(tl, leg_mode=mode, sensed_force_n=sensed)


def _false(ticks: int):
    tl = quiet()
    rows = fr_stance()[:ticks]
    force = tl.foot_force_n.copy()
    force[rows, FR] = 0.0  # the leg is loaded, its MPC force 60 N, its foot in the air
    return copy(tl, foot_force_n=force)


def _stub(lo: float, hi: float):
    tl = quiet()
    rows = fr_swing(lo, hi)[:8]
    force = tl.foot_force_n.copy()
    force[rows, FR] = 50.0
    return copy(tl, foot_force_n=force)


def _slip(speed_mps: float):
    tl = quiet()
    rows = fr_stance()[:40]
    feet = tl.foot_pos_m.copy()
    feet[rows[0] :, FR, 0] += np.clip(np.arange(N - rows[0]), 0, len(rows)) * speed_mps * DT
    return copy(tl, foot_pos_m=feet)


def _flickering_slip(load_n: float):
    """FR sliding at 1.5 m/s through its stance, its load 0 and ``load_n`` every other tick."""
    tl = _slip(1.5)
    force = tl.foot_force_n.copy()
    rows = fr_stance()
    force[rows[1::2], FR] = 0.0
    force[rows[::2], FR] = load_n
    return copy(tl, foot_force_n=force)


def _stems(made_mps: float):
    tl = quiet()
    caught, v = tl.drag_caught.copy(), tl.v_true_mps.copy()
    caught[-360:, FR] = ~tl.scheduled_stance[-360:, FR]  # FR caught through every swing (half the ticks)...
    caught[-360:, FL] = ~tl.scheduled_stance[-360:, FL]  # ...and FL through the others
    v[-360:, 0] = made_mps  # the last 0.9 s, asked for 1 m/s
    return copy(tl, drag_caught=caught, v_true_mps=v, v_est_mps=v.copy())


def _unsolved(ticks: int):
    tl = quiet()
    found = tl.mpc_found.copy()
    found[-200 : -200 + ticks] = 0.0
    return copy(tl, mpc_found=found)


def _on_the_cone(ticks: int, start: int = N - 300):
    tl = quiet()
    f = tl.mpc_force_n.copy()
    rows = slice(start, start + ticks)
    f[rows, :, 0] = tl.friction_coef * f[rows, :, 2]  # every loaded foot on its pyramid's edge
    return copy(tl, mpc_force_n=f)


def _saturated(ticks: int):
    tl = quiet()
    tau = tl.tau_nm.copy()
    tau[-300 : -300 + ticks, 2] = 33.5  # FR calf at its envelope
    return copy(tl, tau_nm=tau)


CASES = {
    "put_back_aftermath": (lambda: _put_back(1.0), lambda: _put_back(3.0)),
    "held_by_ground": (lambda: _held(150.0), lambda: _held(80.0)),
    "estimator_drift": (lambda: _drift(0.7), lambda: _drift(0.4)),
    "missed_touchdown": (lambda: _missed(0.0), lambda: _missed(60.0)),
    "false_touchdown": (lambda: _false(30), lambda: _false(15)),
    "stubbed_swing": (lambda: _stub(0.3, 0.5), lambda: _stub(0.02, 0.15)),
    "stance_slip": (lambda: _slip(1.5), lambda: _slip(0.6)),
    "trapped_by_stems": (lambda: _stems(0.3), lambda: _stems(0.7)),
    "qp_limits": (lambda: _unsolved(4), lambda: _unsolved(1)),
    "motor_saturation": (lambda: _saturated(50), lambda: _saturated(30)),
}


def test_every_rule_has_its_constructed_cases():
    assert set(CASES) == set(R.RULE_NAMES)


@pytest.mark.parametrize("rule", R.RULE_NAMES)
def test_a_constructed_case_triggers_its_rule_and_is_the_root_cause(rule):
    diagnosis = R.diagnose(CASES[rule][0]())
    assert [h.rule for h in diagnosis.hits] == [rule] and diagnosis.cause == rule


@pytest.mark.parametrize("rule", R.RULE_NAMES)
def test_a_case_short_of_the_criterion_triggers_nothing(rule):
    assert R.diagnose(CASES[rule][1]()).hits == ()


def test_more_cases_of_the_rules():
    assert R.diagnose(_tilted_imu(6.0)).cause == "estimator_drift"
    assert R.diagnose(_tilted_imu(4.0)).hits == ()
    assert R.diagnose(_put_back(1.0, put_backs=0)).hits == ()  # a reset is no put-back
    assert R.diagnose(_held(150.0, in_swing=False)).hits == ()  # a planted foot squeezed
    assert R.diagnose(_on_the_cone(100)).cause == "qp_limits"
    assert R.diagnose(_flickering_slip(90.0)).cause == "stance_slip"  # over 40 N on average
    assert R.diagnose(_flickering_slip(50.0)).hits == ()  # under 40 N on average
    assert R.diagnose(_on_the_cone(60)).hits == ()
    hit = R.diagnose(_saturated(50)).root
    assert hit.where == "FR_calf" and hit.value == pytest.approx(33.5)
    assert R.diagnose(_stub(0.3, 0.5)).root.where == "FR"


# --- the root cause -------------------------------------------------------------------------------
def test_the_earliest_onset_is_the_root_cause_and_every_rule_is_listed():
    slip, drift = _slip(1.5), _drift(0.7)  # the slip begins ~0.7 s before the drift
    both = copy(slip, v_est_mps=drift.v_est_mps)
    diagnosis = R.diagnose(both)
    assert [h.rule for h in diagnosis.hits] == ["stance_slip", "estimator_drift"]
    assert diagnosis.cause == "stance_slip"
    assert diagnosis.hits[0].t_s < diagnosis.hits[1].t_s


def test_onsets_at_the_same_tick_go_by_the_rules_order():
    held = _held(150.0)
    rows = np.flatnonzero(held.wall_force_n[:, FR])
    tau = held.tau_nm.copy()
    tau[rows[0] : rows[0] + 50, 1] = 33.5  # FR thigh saturated from the very tick the foot is held
    cone = _on_the_cone(N, start=0).mpc_force_n
    diagnosis = R.diagnose(copy(held, tau_nm=tau, mpc_force_n=cone))
    assert [h.rule for h in diagnosis.hits] == ["qp_limits", "held_by_ground", "motor_saturation"]
    assert diagnosis.hits[1].t_s == diagnosis.hits[2].t_s and diagnosis.cause == "held_by_ground"
    assert diagnosis.standing == ("qp_limits",)


def test_an_onset_long_before_a_fall_is_listed_not_blamed_but_counts_for_a_stuck_robot():
    tl = quiet()
    sat = tl.tau_nm.copy()
    sat[100:160, 2] = 33.5  # 1.75 s before the end
    early = copy(tl, tau_nm=sat)
    fall = R.diagnose(early)
    assert [h.rule for h in fall.hits] == ["motor_saturation"] and fall.cause == R.UNEXPLAINED
    assert R.diagnose(copy(early, kind="stuck")).cause == "motor_saturation"


def test_a_condition_standing_from_the_first_tick_is_the_cause_only_alone():
    tl = _on_the_cone(N, start=0)  # on the cone's edge all along (as in grass)
    alone = R.diagnose(tl)
    assert alone.standing == ("qp_limits",) and alone.cause == "qp_limits"
    with_slip = R.diagnose(copy(tl, foot_pos_m=_slip(1.5).foot_pos_m))
    assert with_slip.cause == "stance_slip" and "qp_limits" in [h.rule for h in with_slip.hits]


def test_ticks_of_the_fall_itself_are_not_read():
    slip = _slip(1.5)
    tilt = slip.tilt_deg.copy()
    tilt[: N // 2 + 200] = 2.0
    tilt[N // 2 :] = 45.0  # tumbling from mid-record: the slip (at ~1.4 s) is part of the fall
    assert R.diagnose(copy(slip, tilt_deg=tilt)).hits == ()


def test_held_onset_finds_the_earliest_long_enough_run():
    mask = np.zeros((20, 2), bool)
    mask[2:4, 0] = True  # too short
    mask[5:9, 1] = True
    mask[12:20, 0] = True
    assert R.held_onset(mask, 3) == (5, 1)
    assert R.held_onset(mask, 9) is None
    assert R.held_onset(mask[:, 0], 1) == (2, 0)
