"""Rare events stated as rates with intervals: failures per distance, and what they predict.

A robot that falls once per few hundred metres cannot be told from one that falls once per
kilometre by a handful of short trials. Failures along a course are counted as a Poisson
process in the distance walked: ``k`` failures over ``d`` metres give the rate ``k / d`` with
the exact (Garwood) interval from the chi-squared quantiles (`scipy.stats.chi2`), and, under
the same model, the chance that ``n`` trials of ``L`` metres each all succeed is
``exp(−n · L · rate)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy import stats

PER_M = 100.0
"""Rates are stated per this many metres."""


@dataclass(frozen=True)
class RateInterval:
    """A failure rate per `PER_M` metres with its exact two-sided interval.

    Attributes
    ----------
    events : failures counted.
    distance_m : metres walked.
    rate : events per `PER_M` m (point estimate).
    low, high : the interval's ends (per `PER_M` m); ``low`` is 0 when no event was seen.
    level : the interval's confidence (0.95).
    """

    events: int
    distance_m: float
    rate: float
    low: float
    high: float
    level: float = 0.95

    def all_succeed(self, trials: int, trial_m: float) -> tuple[float, float, float]:
        """The probability that ``trials`` trials of ``trial_m`` metres all pass without a
        failure: (estimate, low, high), from the rate's estimate and its interval's ends."""
        exposure = trials * trial_m / PER_M
        return (
            math.exp(-exposure * self.rate),
            math.exp(-exposure * self.high),
            math.exp(-exposure * self.low),
        )


def poisson_rate(events: int, distance_m: float, level: float = 0.95) -> RateInterval:
    """The rate of ``events`` failures over ``distance_m`` metres with its exact Poisson interval.

    Raises
    ------
    ValueError
        For a negative count or a distance that is not positive.
    """
    if events < 0 or int(events) != events:
        raise ValueError(f"events must be a whole number ≥ 0, got {events!r}")
    if not (math.isfinite(distance_m) and distance_m > 0):
        raise ValueError(f"distance_m must be positive, got {distance_m!r}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must lie in (0, 1), got {level!r}")
    k, alpha, scale = int(events), 1.0 - level, PER_M / distance_m
    low = 0.0 if k == 0 else 0.5 * stats.chi2.ppf(alpha / 2, 2 * k) * scale
    high = 0.5 * stats.chi2.ppf(1 - alpha / 2, 2 * k + 2) * scale
    return RateInterval(k, float(distance_m), k * scale, float(low), float(high), level)
