"""Why a failure happened: the rule set of ``semloco bench explain``, on a failure's timeline.

A `Timeline` is one failure record (`semloco.sim.forensics.FailureRecord`) with what the
simulator knew worked out by replaying it (`semloco.bench.replay.timeline`): true and
estimated trunk motion, each foot's true and sensed contact, its forces, the contact normals
against the ground's own normal, its slip speed, the leg modes and the scheduler's phase, the
motors' torques against their envelope, the MPC's status and the commanded skill. `diagnose`
runs every rule of `RULES` over it. Each rule is a precise criterion with its thresholds as
named constants below; a rule *triggers* at the first tick where its criterion holds without a
break for the rule's hold time (its *onset*). Every rule but the put-back's only reads the
ticks while the trunk is still up (tilted less than `FALLING_TILT_DEG`, trunk, hips and
thighs off the ground): what happens while the robot tumbles is the fall, not its cause.

The **root cause** is the rule with the earliest onset within `CAUSE_WINDOW_S` before the
failure (a fall unfolds in well under a second; a ``stuck`` failure builds up over the whole
record, so there every onset counts); a rule whose criterion already holds at the record's
first tick has no onset within the record (a standing condition: the MPC on its friction
limits through a whole walk in grass) and is the root cause of a fall only where nothing else
triggers. Rules with the same onset are ordered by `RULES` (the precedence): a put-back's
aftermath and a simulation artefact first (neither is the controller's doing), then the
estimator (its errors feed every contact decision), the contact events (missed and false
touchdowns, stubbed swings), the ground (slips, stems), and last the controller's limits (the
QP, the motors), which are most often its answer to one of the others. A failure no rule
explains is ``"unexplained"``. All triggered rules are listed with their onsets.

=====================  ======================================================================
rule                   triggers when (thresholds: the constants named)
=====================  ======================================================================
put_back_aftermath     the failure came within `PUT_BACK_AFTERMATH_S` of a put-back (onset:
                       the put-back)
held_by_ground         a swinging leg's foot (scheduled swing, mode swing) held for
                       `HELD_HOLD_S` by a force the real ground could not give: a contact
                       carrying over `HELD_FORCE_N` with a horizontal normal (``|n_z|``
                       under `WALL_NORMAL_Z`: a height-field prism's side wall; no facet of
                       the field is that steep), normal forces squeezing it from opposite
                       sides (Σ fᵢ − |Σ fᵢ nᵢ| over `SQUEEZE_FORCE_N`), or a load over
                       `WEDGE_FORCE_N` (`semloco.bench.wedges`). A stance foot squeezed so
                       is planted anyway (quiet walks on rock and gravel show it often); the
                       hold trips the robot when the leg is meant to lift
estimator_drift        for `DRIFT_HOLD_S`: the estimated horizontal trunk velocity off the
                       true one by more than `DRIFT_SPEED_MPS` (each averaged over
                       `DRIFT_WINDOW_S`), or the measured attitude's roll/pitch off the true
                       one by more than `DRIFT_TILT_DEG`
missed_touchdown       a foot on the ground carrying over `TOUCHDOWN_LOAD_N` for
                       `TOUCHDOWN_HOLD_S` while its sensor reads below the scheduler's
                       contact threshold and the controller keeps the leg unloaded, where a
                       sensed touchdown would have loaded it (scheduled stance, or swing past
                       ``early_contact_after``)
false_touchdown        a leg the controller loads (stance or early contact), its MPC force over
                       `TOUCHDOWN_LOAD_N`, whose foot carries under `NO_LOAD_N` for
                       `FALSE_HOLD_S`: a touchdown it believed in that did not happen (a
                       sensor misread, or a stance foot above the ground)
stubbed_swing          a swinging leg (scheduled swing, progress between `STUB_PROGRESS_MIN`
                       and ``early_contact_after``, mode swing) whose foot is pushed by the
                       ground with over `STUB_FORCE_N` for `STUB_HOLD_S`: stopped before its
                       landing point
stance_slip            a foot carrying over `SLIP_LOAD_N` throughout `SLIP_WINDOW_S` (or, in
                       scheduled stance throughout, on average: a foot sliding down a
                       stone's face loses and regains contact tick by tick) that
                       moves along the ground faster than `SLIP_SPEED_MPS` over it
                       (`semloco.sim.failures.SlipWatch`'s thresholds and sample spacing, at
                       every tick)
trapped_by_stems       over `TRAP_WINDOW_S`, the vegetation layer's stems hold a foot
                       (`semloco.terrain.drag.LayerDrag`'s catch) in more than
                       `TRAP_CAUGHT_FRACTION` of the ticks while the trunk makes less than
                       `TRAP_SLOW_FRACTION` of the commanded speed (onset: the first caught
                       tick of the first such window)
qp_limits              the MPC unsolved with stance legs to load for `QP_FAIL_HOLD_S`, or at
                       its limits for `QP_LIMIT_HOLD_S`: every loaded foot's force on an edge
                       of its friction pyramid (within `CONE_EDGE_TOL`) or at the normal-force
                       ceiling
motor_saturation       a joint motor delivering within `SATURATION_MARGIN` of its envelope
                       (the torque available at its speed, in its direction) for
                       `SATURATION_HOLD_S`
=====================  ======================================================================

This module is pure numpy (no simulator), so the rules run, and are tested, on constructed
timelines as well as on replayed ones. The thresholds' notes on quiet walking come from a hand
measurement on walks of the controller before DAQP became its default solver (not stored;
docs/failures.md says how the thresholds were chosen).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from semloco.bench.fall_timeline import (
    FALLING_TILT_DEG,
    JOINTS,
    LEG_MODES,
    LEGS,
    Diagnosis,
    RuleHit,
    Timeline,
    held_onset,
    moving_mean,
)

__all__ = [
    "FALLING_TILT_DEG",
    "JOINTS",
    "LEGS",
    "LEG_MODES",
    "RULES",
    "RULE_NAMES",
    "UNEXPLAINED",
    "Diagnosis",
    "Rule",
    "RuleHit",
    "Timeline",
    "diagnose",
    "held_onset",
    "moving_mean",
]  # fmt: skip

_SWING, _STANCE, _EARLY, _LOST = range(4)

PUT_BACK_AFTERMATH_S = 2.0
"""A failure this soon after a put-back is the put-back's aftermath (the operator stood the
robot where the last one failed, often in the same trap)."""

HELD_FORCE_N = 100.0
"""A contact force above this (about 1.7 times a trotting stance foot's ~60 N) is a hold, not a
graze."""
WALL_NORMAL_Z = 0.1
"""A contact normal whose z component is under this (within 6° of horizontal) is a prism's
side wall: the steepest facet a 5 cm height-field cell gives a 10 cm cobble is 63° (n_z 0.45)."""
SQUEEZE_FORCE_N = 100.0
"""Σ fᵢ - |Σ fᵢ nᵢ| over a foot's contacts (normal forces fᵢ along normals nᵢ) above this:
walls pressing it from opposite sides."""
HELD_HOLD_S = 0.02
WEDGE_FORCE_N = 400.0
"""A foot force no walking load keeps for long (about six times a stance foot's); with
`WEDGE_HOLD_S`, what ``semloco bench wedges`` counts as a wedged foot (stance feet too)."""
WEDGE_HOLD_S = 0.05
"""How long a foot must stay above `WEDGE_FORCE_N` to count as wedged (``bench wedges``)."""

DRIFT_SPEED_MPS = 0.5
"""Estimated minus true horizontal trunk velocity (moving means) beyond which the estimator has
drifted: on asphalt the moving means differ by under 0.15 m/s, on rock and gravel by up to
0.9 m/s for a few ticks (0.5 m/s held 0.1 s: 2 of 92 quiet 2 s windows)."""
DRIFT_WINDOW_S = 0.1
"""Moving-mean window of both velocities: leg odometry jitters tick to tick at touchdowns."""
DRIFT_TILT_DEG = 5.0
"""Measured minus true roll/pitch (angle between the two trunk z axes) beyond which the
attitude is wrong; the A1's IMU filter keeps it within ~1°."""
DRIFT_HOLD_S = 0.1

TOUCHDOWN_LOAD_N = 30.0
"""True foot load above which the foot is on the ground (half a stance foot's)."""
TOUCHDOWN_HOLD_S = 0.02
NO_LOAD_N = 5.0
"""True foot load below which a foot is in the air."""
FALSE_HOLD_S = 0.06
"""Shorter unloaded stances are common on rock and gravel (0.03 s: a quarter of quiet windows)."""

STUB_FORCE_N = 20.0
"""Ground force on a swinging foot above this stops it (a swing foot carries none)."""
STUB_PROGRESS_MIN = 0.2
"""Swing progress before which ground contact is a late lift-off, not a stub."""
STUB_HOLD_S = 0.01

SLIP_LOAD_N = 40.0
"""`semloco.sim.failures.SLIP_LOAD_N`: a foot carrying more holds the robot up."""
SLIP_SPEED_MPS = 1.0
"""A loaded foot moving faster slides: twice `semloco.sim.failures.SLIP_SPEED_MPS`, whose
0.5 m/s loaded feet on rock and gravel pass in a third of quiet 2 s windows (1.0 m/s: 2 of 92)."""
SLIP_WINDOW_S = 0.05
"""`semloco.sim.failures.FALL_CHECK_PERIOD_S`: the span over which a slide is measured (a foot
touching down still moves for a few milliseconds; a planted foot only rolls)."""

TRAP_WINDOW_S = 1.0
"""The span over which a trapped robot is judged (six strides at 3 Hz)."""
TRAP_CAUGHT_FRACTION = 0.5
"""Feet caught this often are held by the stems (in grass at a 1 m/s command three quarters of
the ticks have a caught foot; on deep grass at 0.5 m/s, with its higher swing, three fifths)."""
TRAP_SLOW_FRACTION = 0.5
"""A trunk making less than this fraction of its command is held back (grass at 1 m/s: 0.4;
deep grass at 0.5 m/s: 0.8)."""

QP_FAIL_HOLD_S = 0.005
CONE_EDGE_TOL = 0.02
"""A force within this fraction of μ f_z of the pyramid's edge is on it."""
FZ_MAX_TOL_N = 1.0
QP_LIMIT_HOLD_S = 0.2
"""In vegetation the MPC keeps every loaded foot on its pyramid's edge for whole strides (a
condition present from a record's start is background, `Diagnosis`)."""

SATURATION_MARGIN = 0.03
"""A delivered torque within this fraction of the envelope's limit (at least 0.3 N·m) is at it."""
SATURATION_MIN_GAP_NM = 0.3
SATURATION_HOLD_S = 0.1
"""Thighs reach their peak torque for up to 0.1 s in quiet walks on rock and gravel."""

CAUSE_WINDOW_S = 1.0
"""How long before a failure (other than ``stuck``) an onset may be its root cause; earlier
onsets are listed, not blamed: in quiet 2 s windows of walking a rule triggers in up to a
seventh of them."""

UNEXPLAINED = "unexplained"


def _hit(tl: Timeline, rule: str, onset: tuple[int, int] | None, names, measure: np.ndarray, text: str):
    """A `RuleHit` at ``onset`` (row, column), its value the peak of ``measure`` over the held run."""
    if onset is None:
        return None
    row, col = onset
    m = measure if measure.ndim == 1 else measure[:, col]
    value = float(np.nanmax(m[row : row + max(tl.ticks(0.05), 1)])) if len(m) else float("nan")
    where = names[col] if names else ""
    return RuleHit(rule, float(tl.t_s[row]), where, value, text.format(where=where, value=value))


# --- the rules -------------------------------------------------------------------------------------
def put_back_aftermath(tl: Timeline) -> RuleHit | None:
    """`PUT_BACK_AFTERMATH_S`: a failure soon after a put-back (onset: the put-back, or the
    record's first tick where it began later)."""
    if tl.put_backs < 1 or tl.failure_t_s - tl.placed_t_s > PUT_BACK_AFTERMATH_S:
        return None
    t = max(tl.placed_t_s, float(tl.t_s[0])) if len(tl) else tl.placed_t_s
    since = tl.failure_t_s - tl.placed_t_s
    return RuleHit("put_back_aftermath", t, "", since, f"failed {since:.2f} s after being put back")


def held_by_ground(tl: Timeline) -> RuleHit | None:
    """A foot held by a force the real ground could not give (see the module table)."""
    swinging = ~tl.scheduled_stance & (tl.leg_mode == _SWING) & tl.upright[:, None]
    held = (
        (tl.wall_force_n > HELD_FORCE_N)
        | (tl.squeeze_n > SQUEEZE_FORCE_N)
        | (tl.foot_force_n > WEDGE_FORCE_N)
    )
    onset = held_onset(held & swinging, tl.ticks(HELD_HOLD_S))
    measure = np.maximum(
        np.maximum(tl.wall_force_n, tl.squeeze_n),
        np.where(tl.foot_force_n > WEDGE_FORCE_N, tl.foot_force_n, 0.0),
    )
    return _hit(
        tl,
        "held_by_ground",
        onset,
        LEGS,
        measure,
        "{where} swing foot held by the height field ({value:.0f} N)",
    )


def estimator_drift(tl: Timeline) -> RuleHit | None:
    """Estimated trunk velocity or attitude off the truth (see the module table)."""
    w = tl.ticks(DRIFT_WINDOW_S)
    err = np.linalg.norm(moving_mean(tl.v_est_mps[:, :2], w) - moving_mean(tl.v_true_mps[:, :2], w), axis=1)
    err = np.where(np.isfinite(err), err, 0.0)
    ok = tl.upright & tl.controlled
    hold = tl.ticks(DRIFT_HOLD_S)
    a = held_onset((err > DRIFT_SPEED_MPS) & ok, hold)
    tilt = np.nan_to_num(tl.attitude_error_deg)
    b = held_onset((tilt > DRIFT_TILT_DEG) & ok, hold)
    if a is not None and (b is None or a[0] <= b[0]):
        return _hit(tl, "estimator_drift", a, (), err, "estimated velocity off by {value:.2f} m/s")
    return _hit(tl, "estimator_drift", b, (), tilt, "measured attitude off by {value:.1f}°")


def missed_touchdown(tl: Timeline) -> RuleHit | None:
    """A real touchdown the foot sensor missed (see the module table)."""
    unloaded = (tl.leg_mode == _SWING) | (tl.leg_mode == _LOST)
    counts = tl.scheduled_stance | (tl.swing_progress > tl.early_contact_after)
    missed = (tl.foot_force_n > TOUCHDOWN_LOAD_N) & (tl.sensed_force_n < tl.contact_force_threshold_n)
    mask = missed & unloaded & counts & (tl.upright & tl.controlled)[:, None]
    onset = held_onset(mask, tl.ticks(TOUCHDOWN_HOLD_S))
    return _hit(tl, "missed_touchdown", onset, LEGS, tl.foot_force_n,
                "{where} foot on the ground ({value:.0f} N), its sensor unread")  # fmt: skip


def false_touchdown(tl: Timeline) -> RuleHit | None:
    """A loaded leg whose foot is in the air (see the module table)."""
    loaded = (tl.leg_mode == _STANCE) | (tl.leg_mode == _EARLY)
    relied_on = np.nan_to_num(tl.mpc_force_n[..., 2]) > TOUCHDOWN_LOAD_N
    mask = loaded & relied_on & (tl.foot_force_n < NO_LOAD_N) & (tl.upright & tl.controlled)[:, None]
    onset = held_onset(mask, tl.ticks(FALSE_HOLD_S))
    return _hit(tl, "false_touchdown", onset, LEGS, tl.sensed_force_n,
                "{where} leg loaded with its foot in the air (sensor {value:.0f} N)")  # fmt: skip


def stubbed_swing(tl: Timeline) -> RuleHit | None:
    """A swing foot stopped by the ground before its landing point (see the module table)."""
    p = tl.swing_progress
    swinging = ~tl.scheduled_stance & (tl.leg_mode == _SWING) & (p >= STUB_PROGRESS_MIN)
    swinging &= p <= tl.early_contact_after
    mask = swinging & (tl.foot_force_n > STUB_FORCE_N) & (tl.upright & tl.controlled)[:, None]
    onset = held_onset(mask, tl.ticks(STUB_HOLD_S))
    return _hit(tl, "stubbed_swing", onset, LEGS, tl.foot_force_n, "{where} swing stubbed ({value:.0f} N)")


def stance_slip(tl: Timeline) -> RuleHit | None:
    """A loaded foot sliding (see the module table)."""
    w = tl.ticks(SLIP_WINDOW_S)
    speed = np.zeros(tl.slip_mps.shape)
    mask = np.zeros(speed.shape, bool)
    if len(tl) > w:
        moved = np.linalg.norm(tl.foot_pos_m[w:, :, :2] - tl.foot_pos_m[:-w, :, :2], axis=2)
        speed[:-w] = moved / (w * tl.dt_s)
        view = np.lib.stride_tricks.sliding_window_view
        windows = view(tl.foot_force_n, w + 1, axis=0)
        up = view(tl.upright, w + 1, axis=0).all(axis=1)
        # a foot sliding down a stone's face loses and regains its contact from tick to tick:
        # in scheduled stance throughout, its load counts on average
        standing = view(tl.scheduled_stance, w + 1, axis=0).all(axis=2)
        carried = (windows.min(axis=2) > SLIP_LOAD_N) | (standing & (windows.mean(axis=2) > SLIP_LOAD_N))
        mask[:-w] = carried & (speed[:-w] > SLIP_SPEED_MPS) & up[:, None]
    onset = held_onset(mask, 1)
    return _hit(tl, "stance_slip", onset, LEGS, speed, "{where} foot slid at {value:.2f} m/s")


def trapped_by_stems(tl: Timeline) -> RuleHit | None:
    """The robot held back by stems that catch its feet (see the module table)."""
    w = tl.ticks(TRAP_WINDOW_S)
    if len(tl) < w:
        return None
    windows = np.lib.stride_tricks.sliding_window_view
    caught = windows(tl.drag_caught.any(axis=1), w).mean(axis=1)
    made = np.linalg.norm(windows(tl.v_true_mps[:, :2], w, axis=0).mean(axis=2), axis=1)
    asked = np.nan_to_num(windows(tl.skill[:, 0], w).mean(axis=1))
    upright = windows(tl.upright, w).all(axis=1)
    held = np.flatnonzero((caught > TRAP_CAUGHT_FRACTION) & (made < TRAP_SLOW_FRACTION * asked) & upright)
    if not held.size:
        return None
    start = int(held[0])  # the first such window; its first caught tick is the onset
    row = start + int(np.argmax(tl.drag_caught[start : start + w].any(axis=1)))
    share = float(caught[start])
    return RuleHit("trapped_by_stems", float(tl.t_s[row]), "", share,
                   f"feet caught by stems in {share:.0%} of the ticks, the trunk held back")  # fmt: skip


def qp_limits(tl: Timeline) -> RuleHit | None:
    """The MPC unsolved, or every loaded foot at its force limits (see the module table)."""
    ok = tl.upright & tl.controlled
    unsolved = (tl.mpc_found == 0) & (tl.mpc_variables > 0) & ok
    a = held_onset(unsolved, tl.ticks(QP_FAIL_HOLD_S))
    if a is not None:
        return _hit(tl, "qp_limits", a, (), tl.mpc_variables, "MPC unsolved ({value:.0f} variables)")
    f = np.nan_to_num(tl.mpc_force_n)
    fz = f[..., 2]
    loaded = fz > 0.0
    edge = np.maximum(np.abs(f[..., 0]), np.abs(f[..., 1])) >= (1.0 - CONE_EDGE_TOL) * tl.friction_coef * fz
    at_limit = loaded & (edge | (fz >= tl.fz_max_n - FZ_MAX_TOL_N))
    all_at = loaded.any(axis=1) & (at_limit == loaded).all(axis=1) & ok
    b = held_onset(all_at, tl.ticks(QP_LIMIT_HOLD_S))
    return _hit(tl, "qp_limits", b, (), loaded.sum(axis=1).astype(float),
                "MPC at its limits on every loaded foot ({value:.0f})")  # fmt: skip


def motor_saturation(tl: Timeline) -> RuleHit | None:
    """A motor at its envelope's limit (see the module table)."""
    gap = np.maximum(SATURATION_MARGIN * tl.tau_limit_nm, SATURATION_MIN_GAP_NM)
    mask = (np.abs(tl.tau_nm) >= tl.tau_limit_nm - gap) & (tl.upright & tl.controlled)[:, None]
    onset = held_onset(mask, tl.ticks(SATURATION_HOLD_S))
    return _hit(
        tl, "motor_saturation", onset, JOINTS, np.abs(tl.tau_nm), "{where} motor saturated at {value:.1f} N·m"
    )


@dataclass(frozen=True)
class Rule:
    """A rule of the set: its name, what it says in a sentence, and its check."""

    name: str
    summary: str
    check: Callable[[Timeline], RuleHit | None]


RULES: tuple[Rule, ...] = (
    Rule("put_back_aftermath", "failed soon after a put-back", put_back_aftermath),
    Rule("held_by_ground", "a foot held by the simulated ground (an artefact)", held_by_ground),
    Rule("estimator_drift", "the state estimate drifted from the truth", estimator_drift),
    Rule("missed_touchdown", "a touchdown the foot sensor missed", missed_touchdown),
    Rule("false_touchdown", "a loaded leg with its foot in the air", false_touchdown),
    Rule("stubbed_swing", "a swing foot stopped by the ground", stubbed_swing),
    Rule("stance_slip", "a loaded foot slid", stance_slip),
    Rule("trapped_by_stems", "a foot held back by stems", trapped_by_stems),
    Rule("qp_limits", "the MPC unsolved or at its limits", qp_limits),
    Rule("motor_saturation", "a motor at its torque limit", motor_saturation),
)
"""The rule set, in order of precedence (see the module docstring)."""
RULE_NAMES = tuple(r.name for r in RULES)


def diagnose(tl: Timeline, rules: tuple[Rule, ...] = RULES) -> Diagnosis:
    """Run ``rules`` over ``tl``: the root cause (earliest onset, ties by the rules' order,
    standing conditions last) and every triggered rule by onset."""
    hits = [(h.t_s, k, h) for k, rule in enumerate(rules) if (h := rule.check(tl)) is not None]
    hits.sort(key=lambda x: (x[0], x[1]))
    ordered = tuple(h for _, _, h in hits)
    if tl.kind == "stuck":  # built up over the whole record: every onset counts
        return Diagnosis(ordered[0].rule if ordered else UNEXPLAINED, ordered)
    first = float(tl.t_s[0]) if len(tl) else math.inf
    standing = tuple(h.rule for h in ordered if h.t_s <= first and h.rule != "put_back_aftermath")
    since = tl.failure_t_s - CAUSE_WINDOW_S - 1e-9
    recent = [
        h for h in ordered if (h.t_s >= since or h.rule == "put_back_aftermath") and h.rule not in standing
    ]
    onsets = recent or [h for h in ordered if h.rule in standing]
    return Diagnosis(onsets[0].rule if onsets else UNEXPLAINED, ordered, standing)
