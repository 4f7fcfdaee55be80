"""Rare events stated as rates with intervals: failures per distance, and what they predict.

A robot that falls once per few hundred metres cannot be told from one that falls once per
kilometre by a handful of short trials. Failures along a course are counted as a Poisson
process in the distance walked: ``k`` failures over ``d`` metres give the rate ``k / d`` with
the exact (Garwood) interval from the chi-squared quantiles (`scipy.stats.chi2`), and, under
the same model, the chance that ``n`` trials of ``L`` metres each all succeed is
``exp(−n · L · rate)``.

The other figures of a benchmark come with intervals too, each from `scipy.stats`: a mean over
runs (traversal time) with its bootstrap interval (`bootstrap_mean`), a success rate with its
Wilson interval (`wilson`); and whether two policies differ, by an exact rate-ratio test for
failures (`rate_ratio_test`) and a permutation test for times (`permutation_test_means`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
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


@dataclass(frozen=True)
class Interval:
    """A point estimate with its two-sided interval: ``value`` in [``low``, ``high``]."""

    value: float
    low: float
    high: float
    level: float = 0.95


def bootstrap_mean(values, seed: int = 0, level: float = 0.95, resamples: int = 9999) -> Interval:
    """The mean of ``values`` with its percentile bootstrap interval over them
    (`scipy.stats.bootstrap`, resampling seeded by ``seed``); a single value, or values all
    equal, give an interval of width 0.

    Raises
    ------
    ValueError
        No values, or a value that is not finite.
    """
    data = np.asarray(values, float).ravel()
    if data.size == 0 or not np.all(np.isfinite(data)):
        raise ValueError(f"bootstrap_mean needs finite values, got {data.tolist()!r}")
    mean = float(data.mean())
    if data.size == 1 or np.all(data == data[0]):
        return Interval(mean, mean, mean, level)
    found = stats.bootstrap(
        (data,), np.mean, confidence_level=level, n_resamples=resamples, method="percentile",
        rng=np.random.default_rng(seed),
    )  # fmt: skip
    ci = found.confidence_interval
    return Interval(mean, float(ci.low), float(ci.high), level)


def wilson(successes: int, trials: int, level: float = 0.95) -> Interval:
    """A success rate with its Wilson score interval (`scipy.stats.binomtest`).

    Raises
    ------
    ValueError
        Counts that are not whole, or more successes than trials, or no trials.
    """
    if trials < 1 or not 0 <= successes <= trials or int(successes) != successes or int(trials) != trials:
        raise ValueError(f"wilson needs 0 ≤ successes ≤ trials and trials ≥ 1, got {successes}, {trials}")
    ci = stats.binomtest(int(successes), int(trials)).proportion_ci(level, method="wilson")
    return Interval(successes / trials, float(ci.low), float(ci.high), level)


@dataclass(frozen=True)
class Difference:
    """Whether two policies differ in one figure: the test named, its p-value (two-sided)."""

    test: str
    p_value: float
    statistic: float


def rate_ratio_test(events_a: int, distance_a_m: float, events_b: int, distance_b_m: float) -> Difference:
    """Whether two failure rates differ: the exact conditional test (given ``events_a +
    events_b`` failures, ``events_a`` is binomial with the share ``distance_a / (distance_a +
    distance_b)`` when the rates are equal; `scipy.stats.binomtest`). The statistic is the
    rate ratio a / b (inf when b saw none and a some, nan when neither saw any)."""
    for k, d in ((events_a, distance_a_m), (events_b, distance_b_m)):
        poisson_rate(k, d)  # checks the counts and distances
    total = int(events_a) + int(events_b)
    if total == 0:
        return Difference("exact conditional rate-ratio test", 1.0, math.nan)
    ratio = math.inf if events_b == 0 else (events_a / distance_a_m) / (events_b / distance_b_m)
    share = distance_a_m / (distance_a_m + distance_b_m)
    p_value = stats.binomtest(int(events_a), total, share).pvalue
    return Difference("exact conditional rate-ratio test", float(min(p_value, 1.0)), ratio)


def permutation_test_means(a, b, seed: int = 0, resamples: int = 9999) -> Difference:
    """Whether two samples' means differ: a two-sided permutation test of the difference of
    means (`scipy.stats.permutation_test`, exact where there are fewer distinct splits than
    ``resamples``, seeded by ``seed`` otherwise). The statistic is mean(a) − mean(b). With
    fewer than two values on a side there is no test (`scipy.stats.permutation_test` needs two):
    the p-value is then nan."""
    xa, xb = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    if xa.size == 0 or xb.size == 0 or not (np.all(np.isfinite(xa)) and np.all(np.isfinite(xb))):
        raise ValueError("permutation_test_means needs finite values in both samples")
    if min(xa.size, xb.size) < 2:
        return Difference("none: fewer than two runs on a side", math.nan, float(xa.mean() - xb.mean()))
    found = stats.permutation_test(
        (xa, xb), lambda x, y: np.mean(x) - np.mean(y), permutation_type="independent",
        n_resamples=resamples, alternative="two-sided", rng=np.random.default_rng(seed),
    )  # fmt: skip
    return Difference(
        "permutation test of the difference of means", float(found.pvalue), float(found.statistic)
    )
