"""The trail benchmark's report: one row per policy beside the paper's Table 1, its tables
(Markdown, CSV), its figure and its files.

`semloco.bench.trail` walks the runs and builds a `TrailReport`; this module only summarizes
and formats one, so a stored report can be drawn again without walking anything.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from semloco.bench.report import (
    csv_text,
    looks_note,
    markdown_table,
    profile_note,
    steering_note,
    write_report,
)
from semloco.bench.results import TrailReport, TrailResult, TrailSummary
from semloco.bench.stats import PER_M, bootstrap_mean, poisson_rate
from semloco.policies import display_name, policy_info
from semloco.sim.failures import SLIP_LOOKBACK_S, SLIP_SPEED_MPS

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# the paper's Table 1 (test trail, 450 m): time (min) and failures; None = not finished ("∞")
PAPER_TRAIL = {
    "fixed-slow": (15.0, 0),
    "fixed-mean": (None, 3),
    "fixed-medium": (None, 4),
    "fixed-fast": (None, "10+"),
    "speed-only": (None, 9),
    "gait-only": (None, 2),
    "learned": (9.6, 0),
    "demonstrator": (10.0, 0),
}
# the failure causes the paper names for each row (Sec. 6.2 and Appendix "Details about Robot
# Failures"), in short: the trail table's "paper's causes" column
PAPER_CAUSES = {
    "fixed-slow": "none",
    "fixed-mean": "bumps at speed (grass, gravel)",
    "fixed-medium": "bumps at speed (grass, gravel)",
    "fixed-fast": "bumps at speed (grass, gravel)",
    "speed-only": "the 1.0 m/s gait at other speeds",
    "gait-only": "slips on rocky ground (twice)",
    "learned": "none",
    "demonstrator": "none",
}


def summarize(results: Sequence[TrailResult]) -> tuple[TrailSummary, ...]:
    """One row per policy (in the order of first appearance): its runs' means and totals."""
    rows = []
    for policy in dict.fromkeys(r.policy for r in results):
        rs = [r for r in results if r.policy == policy]
        t = np.array([r.traversal_time_s for r in rs]) / 60.0
        t_ci = bootstrap_mean(t)
        fails = np.array([r.failures for r in rs])
        terr = {}
        for r in rs:
            for k, v in r.speed_by_terrain_mps.items():
                terr.setdefault(k, []).append(v)
        paper = PAPER_TRAIL.get(_paper_key(policy))
        metres = float(sum(r.walked_m for r in rs))
        rows.append(
            TrailSummary(
                policy=policy,
                runs=len(rs),
                time_min_mean=round(float(t.mean()), 2),
                time_min_std=round(float(t.std()), 2),
                failures_mean=round(float(fails.mean()), 2),
                failures_total=int(fails.sum()),
                completed_without_failure=int(sum(1 for r in rs if r.completed and r.failures == 0)),
                completed=int(sum(1 for r in rs if r.completed)),
                reached_m_min=round(float(min(r.reached_m for r in rs)), 1),
                mean_speed_mps=round(float(np.mean([r.mean_speed_mps for r in rs])), 4),
                energy_kj_mean=round(float(np.mean([r.energy_j for r in rs])) / 1e3, 2),
                speed_by_terrain_mps={k: round(float(np.mean(v)), 4) for k, v in terr.items()},
                paper_time_min=None if paper is None else paper[0],
                paper_failures=None if paper is None else paper[1],
                failure_causes=failure_causes(rs),
                fall_causes=fall_causes(rs) or None,
                distance_km=round(metres / 1000.0, 3),
                **failures_per_km(int(fails.sum()), metres),
                privileged=_privileged(rs),
                time_min_low=round(t_ci.low, 2),
                time_min_high=round(t_ci.high, 2),
            )
        )
    return tuple(rows)


def _privileged(results: Sequence[TrailResult]) -> bool | None:
    """Whether the runs' policy was privileged: as the runs kept it, else as its spec's kind
    is registered; None where neither tells (a policy object's runs stored before it was kept)."""
    known = [r.privileged for r in results if r.privileged is not None]
    if known:
        return any(known)
    try:
        return policy_info(results[0].policy).privileged
    except ValueError:
        return None


def failures_per_km(failures: int, metres: float) -> dict[str, float | None]:
    """`TrailSummary`'s failures per km with the ends of their interval (None: nothing walked)."""
    if metres <= 0.0:
        return {"failures_per_km": None, "failures_per_km_low": None, "failures_per_km_high": None}
    rate, scale = poisson_rate(failures, metres), 1000.0 / PER_M
    return {
        "failures_per_km": round(rate.rate * scale, 3),
        "failures_per_km_low": round(rate.low * scale, 3),
        "failures_per_km_high": round(rate.high * scale, 3),
    }


def _paper_key(policy: str) -> str | None:
    """The policy's row of the paper's Table 1 (None: none, or a name of another version)."""
    try:
        return policy_info(policy).paper_key
    except ValueError:
        return None


def failure_causes(results: Sequence[TrailResult]) -> dict[str, int]:
    """Failures of the runs counted by kind and terrain class, most frequent first."""
    return _count(f"{f.kind} on {f.terrain or 'unknown terrain'}" for r in results for f in r.failure_log)


def fall_causes(results: Sequence[TrailResult]) -> dict[str, int]:
    """Falls of the runs counted by cause (``slip``/``bump``, `semloco.sim.failures.SlipWatch`)
    and terrain class, most frequent first; falls recorded without a cause are left out."""
    falls = (f for r in results for f in r.failure_log if f.kind == "fall" and f.cause)
    return _count(f"{f.cause} on {f.terrain or 'unknown terrain'}" for f in falls)


def _count(labels) -> dict[str, int]:
    counts: dict[str, int] = {}
    for label in labels:
        counts[label] = counts.get(label, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def _causes_table(report: TrailReport, paper_trail: bool) -> list[str]:
    """The failure causes per policy beside the paper's (empty when nothing failed)."""
    from semloco.envs.config import EnvConfig

    if not any(r.failure_causes for r in report.summary):
        return []
    rows = [
        [
            display_name(r.policy),
            ", ".join(f"{c}: {n}" for c, n in (r.failure_causes or {}).items()) or "none",
            ", ".join(f"{c}: {n}" for c, n in (r.fall_causes or {}).items()) or "—",
            PAPER_CAUSES.get(_paper_key(r.policy), "—") if paper_trail else "—",
        ]
        for r in report.summary
    ]
    rule = EnvConfig()
    stuck = f"below {rule.stuck_progress_m / rule.stuck_window_s:g} m/s for {rule.stuck_window_s:g} s"
    return [
        "",
        f"Failure causes, all seeds (`stuck`: trapped, {stuck}; `fall`: trunk down or tipped, "
        f"a `slip` when a loaded foot slid faster than {SLIP_SPEED_MPS:g} m/s within "
        f"{SLIP_LOOKBACK_S:g} s before it, else a `bump`):",
        "",
        markdown_table(["policy", "failures by cause", "falls: slip or bump", "paper's causes"], rows),
    ]


def format_trail(report: TrailReport) -> str:
    """The report's Markdown: the summary table, the mean speed by terrain and the failure
    causes."""
    paper_trail = Path(str(report.trail)).stem == "paper_test_trail"  # the paper's numbers are for it
    rated = any(r.failures_per_km is not None for r in report.summary)
    rows = []
    for r in report.summary:
        paper_failures = r.paper_failures if paper_trail else None
        pt = "—" if paper_failures is None else ("∞" if r.paper_time_min is None else f"{r.paper_time_min}")
        pf = "—" if paper_failures is None else str(paper_failures)
        time_txt = f"{r.time_min_mean:.2f} ± {r.time_min_std:.2f}"
        if r.time_min_low is not None and r.runs > 1:
            time_txt += f" ({r.time_min_low:.2f} to {r.time_min_high:.2f})"
        if r.completed < r.runs:  # gave up after max_failures
            time_txt = f"∞ ({r.runs - r.completed}/{r.runs} stopped, at ≥ {r.reached_m_min:.0f} m)"
        per_km = []  # reports stored before the rates lack their column
        if rated:
            low, high = r.failures_per_km_low, r.failures_per_km_high
            per_km = ["—" if low is None else f"{r.failures_per_km:.2f} ({low:.2f} to {high:.2f})"]
        rows.append(
            [
                display_name(r.policy) + (" (privileged)" if r.privileged else ""),
                time_txt,
                f"{r.failures_mean:g}",
                *per_km,
                f"{r.mean_speed_mps:.3f}",
                f"{r.energy_kj_mean:.1f}",
                pt,
                pf,
            ]
        )
    header = [
        "policy",
        "time (min)",
        "failures",
        *(["failures per km (95 %)"] if rated else []),
        "mean speed (m/s)",
        "energy (kJ)",
        "paper time (min)",
        "paper failures",
    ]
    terrains = list(dict.fromkeys(k for r in report.summary for k in r.speed_by_terrain_mps))
    by_terrain = [
        [display_name(r.policy)] + [f"{r.speed_by_terrain_mps.get(t, float('nan')):.2f}" for t in terrains]
        for r in report.summary
    ]
    lines = [
        f"Trail benchmark: {report.trail}{profile_note(report.profile)}{looks_note(report.looks)}"
        f"{steering_note(report.steering)}, "
        f"{report.repeats} repeat(s) per policy. Time is the "
        "traversal time with failed robots put back on their feet; the paper writes ∞ for any run "
        "with a failure."
        + (
            " Failures per km are counted over the distance every seed walked, with their exact "
            "95 % Poisson interval."
            if rated
            else ""
        ),
        "",
        markdown_table(header, rows),
        "",
        "Mean speed by terrain (m/s):",
        "",
        markdown_table(["policy", *terrains], by_terrain),
        *_causes_table(report, paper_trail),
    ]
    return "\n".join(lines) + "\n"


def trail_csv(report: TrailReport) -> str:
    """One CSV line per run."""
    header = ["policy", "seed", "completed", "traversal_time_s", "failures", "mean_speed_mps", "energy_j"]
    rows = [
        [r.policy, r.seed, r.completed, r.traversal_time_s, r.failures, r.mean_speed_mps, r.energy_j]
        for r in report.runs
    ]
    return csv_text(header, rows)


def path_plot(report: TrailReport) -> Figure:
    """The report's figure: each run's path along the trail, one labelled row per run (policy
    and seed), the terrain classes as coloured bands, failures marked by cause
    (`semloco.bench.figures.trail_paths_figure`)."""
    from semloco.bench.figures import trail_paths_figure

    return trail_paths_figure(report, label=display_name)


def write_trail_report(report: TrailReport, out: Path) -> None:
    """``trail.json``, ``trail.csv``, ``trail.md``, ``trail_paths.png`` and ``trail_paths.svg`` in
    ``out``."""
    write_report(
        out,
        "trail",
        report.to_json(),
        csv=trail_csv(report),
        markdown=format_trail(report),
        picture=path_plot(report),
        picture_name="trail_paths.png",
        settings=trail_settings(report),
    )


def run_digests(report: TrailReport, key: str) -> list[str]:
    """The distinct values of a digest its runs are keyed by (``"physics"``, ``"controller"``),
    sorted; "" for runs stored before it was kept."""
    return sorted({str(getattr(r, key) or "") for r in report.runs})


def trail_settings(report: TrailReport) -> dict[str, Any]:
    """What a trail report's numbers depend on beside the policies, from its runs: the trail,
    its physics digests, the controller settings digests, the robot profile and the steering
    (the runs' own keys), and the digest of the catalogue as it is now."""
    from semloco.terrain import load_catalogue
    from semloco.terrain.catalogue import catalogue_digest

    return {
        "trail": report.trail,
        "physics": run_digests(report, "physics"),
        "controller": run_digests(report, "controller"),
        "profile": report.profile,
        "steering": report.steering,
        "catalogue": catalogue_digest(list(load_catalogue().values())),
    }
