"""Rare events as rates: the exact Poisson interval and what it predicts; the sweep's long-course cells."""

import math

import pytest

from semloco.bench.results import SweepReport, SweepTrial
from semloco.bench.stats import poisson_rate
from semloco.bench.sweep import (
    PAPER_TRIAL_M,
    fall_rate,
    max_safe_speed_from_rates,
    recount,
    run_sweep,
    sweep_cell,
)


def test_the_poisson_interval_is_garwoods_exact_one():
    none = poisson_rate(0, 100.0)
    assert (none.rate, none.low) == (0.0, 0.0)
    assert none.high == pytest.approx(3.6889, abs=1e-4)  # −ln(0.025): the rule of three's exact form
    one = poisson_rate(1, 100.0)
    assert (one.low, one.high) == pytest.approx((0.02532, 5.5716), abs=1e-4)
    ten = poisson_rate(10, 1000.0)  # per 100 m: ten failures over a kilometre is 1 per 100 m
    assert (
        ten.rate == 1.0
        and ten.low == pytest.approx(0.4795, abs=1e-4)
        and ten.high == pytest.approx(1.839, abs=1e-3)
    )


def test_five_trials_succeed_with_the_rate_s_chance_and_its_interval_brackets_it():
    rate = poisson_rate(2, 300.0)
    p, low, high = rate.all_succeed(5, 15.0)
    assert p == pytest.approx(math.exp(-5 * 15.0 * 2 / 300.0))
    assert low < p < high <= 1.0


@pytest.mark.parametrize("events, distance", [(-1, 10.0), (1.5, 10.0), (1, 0.0), (1, math.inf)])
def test_bad_counts_and_distances_are_refused(events, distance):
    with pytest.raises(ValueError, match=r"events|distance_m"):
        poisson_rate(events, distance)


def _trial(speed: float, trial: int, kinds: tuple[str, ...], distance: float = 20.0) -> SweepTrial:
    first = kinds[0].split(":") if kinds else None
    return SweepTrial(
        terrain="rock", speed_mps=speed, trial=trial, success=not kinds,
        failure=None if first is None else first[0],
        cause=None if first is None or len(first) < 2 else first[1],
        x_m=22.0, time_s=40.0, distance_m=distance, failure_kinds=kinds,
    )  # fmt: skip


def test_a_cell_counts_every_failure_of_its_trials_and_the_safe_speed_follows_p_five_of_five():
    trials = [
        _trial(0.5, 0, ()), _trial(0.5, 1, ()),
        _trial(1.0, 0, ("fall:slip",)), _trial(1.0, 1, ("fall:bump", "stuck")),
        _trial(1.5, 0, ("fall:slip",) * 4), _trial(1.5, 1, ("fall:bump",) * 3),
    ]  # fmt: skip
    rates = {str(s): fall_rate([t for t in trials if t.speed_mps == s]) for s in (0.5, 1.0, 1.5)}
    assert rates["1.0"].failures == 3 and rates["1.0"].distance_m == 40.0
    assert rates["1.0"].kinds == {"fall:bump": 1, "fall:slip": 1, "stuck": 1}
    assert rates["1.0"].per_100m == pytest.approx(7.5)
    assert rates["1.0"].p_all_of_five == pytest.approx(math.exp(-5 * PAPER_TRIAL_M * 0.075), abs=1e-4)
    assert rates["0.5"].p_all_of_five == 1.0
    assert max_safe_speed_from_rates(rates, (0.5, 1.0, 1.5)) == 0.5


def test_a_long_course_trial_short_of_its_end_in_time_is_a_too_slow_failure_and_no_success():
    trials = [
        _trial(1.0, 0, (), distance=20.0),
        _trial(1.0, 1, ("stuck",), distance=12.5),
        _trial(1.0, 2, (), distance=15.0),
    ]
    rate = fall_rate(trials, trial_m=20.0)
    assert rate.kinds == {"stuck": 1, "too_slow": 2} and rate.distance_m == 47.5
    assert fall_rate(trials).kinds == {"stuck": 1}  # no stretch given: every trial taken as reached
    cell = sweep_cell(trials, "rock", (1.0,), 1.0, trial_m=20.0)
    assert cell.success_rate["1.0"] == pytest.approx(1 / 3)  # the only one that reached its end
    assert cell.failures == ("stuck", "too_slow")


def test_recounting_a_stored_report_counts_its_short_trials_without_walking():
    trials = tuple(_trial(0.5, i, (), distance=20.0 if i == 0 else 30.0) for i in range(4))
    stored = SweepReport(
        speeds_mps=(0.5,), trials=4, distance_m=120.0,
        terrains={"rock": sweep_cell(trials, "rock", (0.5,), 0.5)}, runs=trials, wall_s=1.0,
    )  # fmt: skip
    assert stored.terrains["rock"].fall_rates["0.5"].failures == 0  # counted as before the rule
    again = recount(SweepReport.from_json(stored.to_json()))
    assert again.terrains["rock"].fall_rates["0.5"].kinds == {"too_slow": 1}
    assert again.terrains["rock"].success_rate["0.5"] == 0.75 and again.runs == stored.runs


def test_a_long_course_sweep_walks_the_distance_on_fresh_terrain_and_reports_rates(tmp_path):
    report = run_sweep(["asphalt"], speeds=(0.5,), trials=2, distance_m=4.0, run_dir=tmp_path / "runs")
    trials = report.runs
    assert [t.trial for t in trials] == [0, 1] and len({t.terrain_seed for t in trials}) == 2
    assert all(t.distance_m == pytest.approx(2.0, abs=0.05) and t.failure_kinds == () for t in trials)
    cell = report.terrains["asphalt"]
    rate = cell.fall_rates["0.5"]
    assert rate.failures == 0 and rate.distance_m == pytest.approx(4.0, abs=0.1) and rate.p_all_of_five == 1.0
    again = SweepReport.from_json(report.to_json())
    assert again.terrains["asphalt"].fall_rates["0.5"] == rate and again.distance_m == 4.0


def test_a_mean_over_runs_has_a_bootstrap_interval_that_brackets_it_and_repeats_for_a_seed():
    from semloco.bench.stats import bootstrap_mean

    times = [11.7, 11.8, 11.75, 11.9, 11.6]
    ci = bootstrap_mean(times, seed=3)
    assert ci.value == pytest.approx(11.75) and ci.low < ci.value < ci.high and ci.high - ci.low < 0.3
    assert bootstrap_mean(times, seed=3) == ci
    assert bootstrap_mean([12.0]) == bootstrap_mean([12.0, 12.0]) == type(ci)(12.0, 12.0, 12.0)
    with pytest.raises(ValueError, match="finite values"):
        bootstrap_mean([1.0, math.inf])


def test_a_success_rate_has_the_wilson_interval():
    from semloco.bench.stats import wilson

    four_of_five = wilson(4, 5)
    assert four_of_five.value == 0.8
    # the Wilson score interval of 4/5 at 95 %: (0.3755, 0.9638)
    assert (four_of_five.low, four_of_five.high) == pytest.approx((0.3755, 0.9638), abs=1e-4)
    assert wilson(5, 5).high == 1.0 and wilson(0, 5).low == 0.0
    with pytest.raises(ValueError, match="successes ≤ trials"):
        wilson(6, 5)


def test_the_rate_ratio_test_tells_clear_differences_from_equal_rates():
    from semloco.bench.stats import rate_ratio_test

    equal = rate_ratio_test(5, 1000.0, 5, 1000.0)
    assert equal.p_value == pytest.approx(1.0) and equal.statistic == 1.0
    clear = rate_ratio_test(20, 1000.0, 2, 1000.0)
    assert clear.p_value < 0.001 and clear.statistic == 10.0
    # three failures against none over the same distance cannot be told apart at 5 %
    assert rate_ratio_test(3, 1350.0, 0, 1350.0).p_value == pytest.approx(0.25)
    assert rate_ratio_test(0, 100.0, 0, 100.0).p_value == 1.0


def test_the_permutation_test_is_exact_for_three_runs_a_side():
    from semloco.bench.stats import permutation_test_means

    apart = permutation_test_means([11.7, 11.8, 11.75], [16.4, 16.3, 16.35])
    # 20 ways to split six runs in three and three; the observed split is one of the two extremes
    assert apart.p_value == pytest.approx(0.1) and apart.statistic == pytest.approx(-4.6)
    assert permutation_test_means([1.0, 2.0, 3.0], [2.0, 1.0, 3.0]).p_value == pytest.approx(1.0)
    assert math.isnan(permutation_test_means([1.0], [2.0, 3.0]).p_value)  # one run: no test
