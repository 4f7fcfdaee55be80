"""Two trail results side by side: whether they may be compared, and whether policies differ.

Two results are comparable when their numbers were made the same way: the same trail, the
same terrain physics (each run's physics digest), the same controller settings (each run's
controller digest), the same robot profile and the same steering, and, for two suite results
(`semloco.bench.suite`), the same suite version. `comparability` lists every reason they are
not. For each policy in both (or each pair named), `compare_reports` gives the
traversal time's mean with its bootstrap interval and the failures per km with their exact
Poisson interval on either side, and whether they differ: a permutation test of the times and
an exact rate-ratio test of the failures (`semloco.bench.stats`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from semloco.bench.report import markdown_table, read_report_json
from semloco.bench.results import TrailReport, TrailResult
from semloco.bench.stats import (
    Difference,
    Interval,
    RateInterval,
    bootstrap_mean,
    permutation_test_means,
    poisson_rate,
    rate_ratio_test,
)
from semloco.bench.trail_report import run_digests

PER_KM = 10.0
"""`RateInterval`'s per-100-m figures times this are per km."""


@dataclass(frozen=True)
class StoredResult:
    """A result to compare: its trail reports by trail, and its suite version (None: a
    benchmark's report, not a suite's)."""

    trails: dict[str, TrailReport]
    suite_version: str | None = None


def load_result(path: Path | str) -> StoredResult:
    """A trail report (``trail.json`` or its folder) or a suite result (``suite.json`` or its
    folder: its trail part's reports, ``trail/<trail>/trail.json``).

    Raises
    ------
    ValueError
        A path with neither, or a file that is not one.
    """
    path = Path(path)
    suite_file = path / "suite.json" if path.is_dir() else path
    if suite_file.name == "suite.json" and suite_file.is_file():
        _, data = read_report_json(suite_file, "suite.json", "suite result")
        trails = data.get("figures", {}).get("trail", {})
        folder = suite_file.parent / "trail"
        return StoredResult(
            {t: load_trail_report(folder / Path(t).stem) for t in trails}, data.get("version")
        )
    report = load_trail_report(path)
    return StoredResult({report.trail: report})


def load_trail_report(path: Path | str) -> TrailReport:
    """A stored trail report: ``trail.json`` or a report folder holding one.

    Raises
    ------
    ValueError
        A path with no trail report, or a file that is not one.
    """
    file, data = read_report_json(path, "trail.json", "trail report")
    try:
        return TrailReport.from_json(data)
    except (ValueError, TypeError, KeyError) as err:
        raise ValueError(f"{file}: not a trail report ({err})") from None


@dataclass(frozen=True)
class Comparability:
    """Whether two results may be compared; ``reasons`` why not (empty when they may)."""

    reasons: tuple[str, ...]

    @property
    def comparable(self) -> bool:
        return not self.reasons


def result_comparability(a: StoredResult, b: StoredResult) -> Comparability:
    """`comparability` of two stored results: their suite versions, then each trail in both
    (a suite against a single report: the trails they share)."""
    reasons = []
    if a.suite_version != b.suite_version and a.suite_version is not None and b.suite_version is not None:
        reasons.append(f"suite version: {a.suite_version} against {b.suite_version}")
    shared = [t for t in a.trails if t in b.trails]
    if not shared:
        reasons.append(f"no trail in both: {sorted(a.trails)} against {sorted(b.trails)}")
    for trail in shared:
        reasons.extend(comparability(a.trails[trail], b.trails[trail]).reasons)
    return Comparability(tuple(reasons))


def comparability(a: TrailReport, b: TrailReport) -> Comparability:
    """Every difference between how ``a`` and ``b`` were made that changes their numbers."""
    reasons = []
    if a.trail != b.trail:
        reasons.append(f"trail: {a.trail!r} against {b.trail!r}")
    for what, name in (("terrain physics digest", "physics"), ("controller settings digest", "controller")):
        da, db = run_digests(a, name), run_digests(b, name)
        if da != db:
            reasons.append(f"{what}: {da} against {db}")
    if a.profile != b.profile:
        reasons.append(f"robot profile: {a.profile!r} against {b.profile!r}")
    if a.steering != b.steering:
        reasons.append(f"steering: {a.steering!r} against {b.steering!r}")
    return Comparability(tuple(reasons))


@dataclass(frozen=True)
class PolicyFigures:
    """One policy's runs in one result: time (min) with its interval, failures per 100 m."""

    policy: str
    runs: int
    time_min: Interval
    rate: RateInterval
    times_min: tuple[float, ...]


@dataclass(frozen=True)
class PolicyComparison:
    """One policy of ``a`` against one of ``b``, with the two tests."""

    a: PolicyFigures
    b: PolicyFigures
    time_test: Difference
    failure_test: Difference


def policy_figures(report: TrailReport, policy: str) -> PolicyFigures:
    """``policy``'s figures over its runs in ``report`` (`ValueError` naming the policies it has)."""
    runs: list[TrailResult] = [r for r in report.runs if r.policy == policy]
    if not runs:
        known = ", ".join(dict.fromkeys(r.policy for r in report.runs))
        raise ValueError(f"no runs of policy {policy!r} in the result (it has: {known})")
    times = tuple(r.traversal_time_s / 60.0 for r in runs)
    metres = sum(r.walked_m for r in runs)
    failures = sum(r.failures for r in runs)
    return PolicyFigures(
        policy, len(runs), bootstrap_mean(times), poisson_rate(failures, max(metres, 1e-9)), times
    )


def compare_reports(
    a: TrailReport, b: TrailReport, pairs: Sequence[tuple[str, str]] | None = None
) -> tuple[PolicyComparison, ...]:
    """Each pair (a policy of ``a``, one of ``b``) compared; None: every policy in both, by name."""
    if pairs is None:
        in_b = {r.policy for r in b.runs}
        pairs = [(p, p) for p in dict.fromkeys(r.policy for r in a.runs) if p in in_b]
    out = []
    for name_a, name_b in pairs:
        fa, fb = policy_figures(a, name_a), policy_figures(b, name_b)
        out.append(
            PolicyComparison(
                fa,
                fb,
                permutation_test_means(fa.times_min, fb.times_min),
                rate_ratio_test(fa.rate.events, fa.rate.distance_m, fb.rate.events, fb.rate.distance_m),
            )
        )
    return tuple(out)


def _time(f: PolicyFigures) -> str:
    return f"{f.time_min.value:.2f} ({f.time_min.low:.2f} to {f.time_min.high:.2f})"


def _rate(f: PolicyFigures) -> str:
    r = f.rate
    return f"{r.events} · {r.rate * PER_KM:.2f} ({r.low * PER_KM:.2f} to {r.high * PER_KM:.2f})"


def _p(test: Difference) -> str:
    return "—" if math.isnan(test.p_value) else f"{test.p_value:.3g}"


def _names(c: PolicyComparison) -> str:
    from semloco.policies import display_name

    a, b = display_name(c.a.policy), display_name(c.b.policy)
    return a if a == b else f"{a} / {b}"


def format_comparison(rows: Sequence[PolicyComparison]) -> str:
    """The side-by-side Markdown table, with the tests' p-values and what they are."""
    table = markdown_table(
        ["policy (A / B)", "runs", "time A (min)", "time B (min)", "p (time)", "failures · per km A",
         "failures · per km B", "p (failures)"],
        [
            [_names(c), f"{c.a.runs} / {c.b.runs}", _time(c.a), _time(c.b), _p(c.time_test),
             _rate(c.a), _rate(c.b), f"{c.failure_test.p_value:.3g}"]
            for c in rows
        ],
    )  # fmt: skip
    return (
        table + "\n\nTimes: the mean over runs with its 95 % percentile bootstrap interval; p (time) from a "
        "two-sided permutation test of the difference of means. Failures per km with their exact 95 % "
        "Poisson interval over the distance walked; p (failures) from the exact conditional rate-ratio test."
    )


def comparison_json(verdict: Comparability, rows: Sequence[PolicyComparison]) -> dict:
    """The comparison as JSON: ``comparable``, ``reasons`` and one entry per pair."""

    def side(f: PolicyFigures) -> dict:
        return {
            "policy": f.policy,
            "runs": f.runs,
            "time_min": f.time_min.value,
            "time_min_low": f.time_min.low,
            "time_min_high": f.time_min.high,
            "failures": f.rate.events,
            "distance_km": f.rate.distance_m / 1000.0,
            "failures_per_km": f.rate.rate * PER_KM,
            "failures_per_km_low": f.rate.low * PER_KM,
            "failures_per_km_high": f.rate.high * PER_KM,
        }

    return {
        "comparable": verdict.comparable,
        "reasons": list(verdict.reasons),
        "pairs": [
            {
                "a": side(c.a),
                "b": side(c.b),
                "time_test": {
                    "test": c.time_test.test,
                    "p_value": None if math.isnan(c.time_test.p_value) else c.time_test.p_value,
                },
                "failure_test": {
                    "test": c.failure_test.test,
                    "p_value": c.failure_test.p_value,
                    "rate_ratio": c.failure_test.statistic
                    if math.isfinite(c.failure_test.statistic)
                    else None,
                },
            }
            for c in rows
        ],
    }


def standing(mine: Path | str, baseline: Path | str) -> tuple[Comparability, tuple[PolicyComparison, ...]]:
    """Where the policies of result ``mine`` stand against those of ``baseline`` (the
    leaderboard's stored suite result, say): every policy of ``mine`` that ``baseline`` lacks,
    against every policy of ``baseline``, trail by trail; nothing where the two are not
    comparable (the verdict says why)."""
    a, b = load_result(mine), load_result(baseline)
    verdict = result_comparability(a, b)
    if not verdict.comparable:
        return verdict, ()
    rows = []
    for trail in (t for t in a.trails if t in b.trails):
        theirs = list(dict.fromkeys(r.policy for r in b.trails[trail].runs))
        ours = [p for p in dict.fromkeys(r.policy for r in a.trails[trail].runs) if p not in theirs]
        rows.extend(compare_reports(a.trails[trail], b.trails[trail], [(p, q) for p in ours for q in theirs]))
    return verdict, tuple(rows)
