"""A sweep's cells counted from its trials: failures per 100 m with their interval, the success
rate, and the safe speed by the sweep's rule.

`sweep_cell` makes one class's `SweepCell` from the trials `semloco.bench.sweep.run_sweep`
walked; `recount` counts a stored report's cells again, from its trials, by this version's rule,
without walking. A classic trial (one crossing) is a success or fails once; a long-course trial
(the robot put back after every failure) brings every failure the judge logged, and one
`TOO_SLOW` failure where it did not reach the end of its stretch in time.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from semloco.bench.results import FallRate, SweepCell, SweepReport, SweepTrial
from semloco.bench.stats import poisson_rate, wilson

PAPER_TRIAL_M = 15.0
"""The length of one trial of the paper's per-terrain experiment that the fall rates predict
for: the paper gives none; its terrain patches are a few body lengths to some tens of metres,
and the classic sweep's courses cross 15 m of the class, so the two sweeps' trials match."""

SAFE_P_ALL_OF_FIVE = 0.5
"""A long-course cell is safe when five trials of `PAPER_TRIAL_M` all succeed with at least this
probability (the rate's estimate), as are all slower cells."""

TOO_SLOW = "too_slow"
"""The failure of a trial that did not cross the class's stretch in twice the nominal time."""

REACHED_TOL_M = 0.01
"""A long-course trial that walked its stretch to within this reached its end."""


def reached_end(trial: SweepTrial, trial_m: float) -> bool:
    """Whether a long-course trial walked its whole stretch of ``trial_m`` metres of the class
    before its time ran out (twice the nominal time, `semloco.bench.sweep.run_distance_trial`)."""
    return (trial.distance_m or 0.0) >= trial_m - REACHED_TOL_M


def fall_rate(trials: Sequence[SweepTrial], trial_m: float | None = None) -> FallRate:
    """The failures of a cell's long-course trials per 100 m, with their interval and what they
    predict for five trials of `PAPER_TRIAL_M` (`semloco.bench.stats.poisson_rate`).

    With ``trial_m`` (each trial's stretch), a trial that did not reach its end in time counts
    one ``"too_slow"`` failure besides those the failure judge logged, as a classic trial that
    does not cross in time fails (`semloco.bench.sweep.run_trial`): a crawl below half the
    asked speed is no safe walk, though no 6 s of it is slow enough to be judged stuck."""
    kinds = Counter(k for t in trials for k in (t.failure_kinds or ()))
    if trial_m is not None:
        kinds.update({TOO_SLOW: sum(1 for t in trials if not reached_end(t, trial_m))})
        kinds = +kinds  # drop a zero count
    distance = float(sum(t.distance_m or 0.0 for t in trials))
    rate = poisson_rate(sum(kinds.values()), max(distance, 1e-9))
    p, p_low, p_high = rate.all_succeed(5, PAPER_TRIAL_M)
    return FallRate(
        failures=rate.events, distance_m=round(distance, 2), per_100m=round(rate.rate, 4),
        low_per_100m=round(rate.low, 4), high_per_100m=round(rate.high, 4), trial_m=PAPER_TRIAL_M,
        p_all_of_five=round(p, 4), p_all_of_five_low=round(p_low, 4), p_all_of_five_high=round(p_high, 4),
        kinds=dict(sorted(kinds.items())),
    )  # fmt: skip


def max_safe_speed(results: Sequence[SweepTrial], speeds) -> float:
    """Highest speed such that it and every slower speed succeeded in all trials (0 if none)."""
    safe = 0.0
    for speed in sorted(speeds):
        trials = [r for r in results if r.speed_mps == speed]
        if not trials or not all(r.success for r in trials):
            break
        safe = speed
    return safe


def sweep_cell(
    results: Sequence[SweepTrial],
    terrain: str,
    speeds,
    catalogue_safe_mps: float,
    trial_m: float | None = None,
) -> SweepCell:
    """One class's `SweepCell` from its trials among ``results``: success rate per speed,
    failure kinds, falls by cause and the measured safe speed. ``trial_m``: each long-course
    trial's stretch, so that a trial short of its end counts as ``"too_slow"`` (`fall_rate`)
    and is no success; None: every trial is taken to have reached its end."""
    rows = [r for r in results if r.terrain == terrain]
    long = bool(rows) and all(r.distance_m is not None for r in rows)
    rates = (
        {str(s): fall_rate([r for r in rows if r.speed_mps == s], trial_m) for s in speeds} if long else None
    )
    causes = Counter(k.split(":", 1)[1] for r in rows for k in (r.failure_kinds or ()) if ":" in k)
    if not long:
        causes = Counter(r.cause for r in rows if r.cause)

    def succeeded(r: SweepTrial) -> bool:
        return r.success and (not long or trial_m is None or reached_end(r, trial_m))

    kinds = {k.split(":")[0] for r in rows for k in (r.failure_kinds or (r.failure,)) if k}
    if rates and any(TOO_SLOW in rate.kinds for rate in rates.values()):
        kinds.add(TOO_SLOW)
    return SweepCell(
        success_rate={
            str(s): float(np.mean([succeeded(r) for r in rows if r.speed_mps == s])) for s in speeds
        },
        success_interval={str(s): _wilson([succeeded(r) for r in rows if r.speed_mps == s]) for s in speeds},
        failures=tuple(sorted(kinds)),
        max_safe_speed_mps=max_safe_speed_from_rates(rates, speeds) if long else max_safe_speed(rows, speeds),
        catalogue_max_safe_speed_mps=catalogue_safe_mps,
        fall_causes=dict(sorted(causes.items())) or None,
        fall_rates=rates,
    )


def recount(report: SweepReport) -> SweepReport:
    """``report`` with its cells counted again from its stored trials by this version's rule
    (`sweep_cell`): a long-course report stored before a trial short of its end counted as
    ``"too_slow"`` gets that count, with no walk repeated."""
    trial_m = None if report.distance_m is None else report.distance_m / report.trials
    cells = {
        name: sweep_cell(report.runs, name, report.speeds_mps, cell.catalogue_max_safe_speed_mps, trial_m)
        for name, cell in report.terrains.items()
    }
    return replace(report, terrains=cells)


def _wilson(successes: list[bool]) -> tuple[float, float]:
    ci = wilson(sum(successes), len(successes))
    return round(ci.low, 4), round(ci.high, 4)


def max_safe_speed_from_rates(rates: dict[str, FallRate], speeds) -> float:
    """Highest speed such that it and every slower speed make five trials of `PAPER_TRIAL_M`
    all succeed with a chance of at least `SAFE_P_ALL_OF_FIVE` (0 if none)."""
    safe = 0.0
    for speed in sorted(speeds):
        if rates[str(speed)].p_all_of_five < SAFE_P_ALL_OF_FIVE:
            break
        safe = speed
    return safe
