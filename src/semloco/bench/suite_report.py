"""A suite result's figures and page: each part's figures with their intervals, as JSON, and
the Markdown tables of `semloco bench suite` and the leaderboard."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from semloco.bench.report import markdown_table
from semloco.bench.stats import wilson
from semloco.bench.sweep_report import PAPER_MAX_SAFE_SPEED_MPS

if TYPE_CHECKING:
    from semloco.bench.field_results import FieldReport
    from semloco.bench.results import SweepReport, TrailReport, UnseenReport


@dataclass(frozen=True)
class SuiteReports:
    """What `run_suite` walked: each part's report (None: the suite has no such part)."""

    trail: dict[str, TrailReport] | None
    unseen: UnseenReport | None
    sweep: SweepReport | None
    field: FieldReport | None


def suite_figures(reports: SuiteReports) -> dict[str, Any]:
    """Each part's figures with their intervals, as JSON."""
    figures: dict[str, Any] = {}
    if reports.trail is not None:
        figures["trail"] = {
            trail: [
                {
                    "policy": s.policy,
                    "privileged": s.privileged,
                    "runs": s.runs,
                    "completed": s.completed,
                    "reached_m_min": s.reached_m_min,
                    "time_min": s.time_min_mean,
                    "time_min_low": s.time_min_low,
                    "time_min_high": s.time_min_high,
                    "failures": s.failures_total,
                    "distance_km": s.distance_km,
                    "failures_per_km": s.failures_per_km,
                    "failures_per_km_low": s.failures_per_km_low,
                    "failures_per_km_high": s.failures_per_km_high,
                    "paper_time_min": s.paper_time_min,
                    "paper_failures": s.paper_failures,
                }
                for s in report.summary
            ]
            for trail, report in reports.trail.items()
        }
    if reports.unseen is not None:
        figures["unseen"] = [
            {
                "trail": r.trail,
                "policy": r.policy,
                "runs": r.runs,
                "mean_speed_mps": r.mean_speed_mps,
                "failures": r.failures_total,
                "paper_mean_speed_mps": r.paper_mean_speed_mps,
            }
            for r in reports.unseen.rows
        ]
    if reports.sweep is not None:
        figures["sweep"] = _sweep_figures(reports.sweep)
    if reports.field is not None:
        figures["field"] = _field_figures(reports.field)
    return figures


def _sweep_figures(report: SweepReport) -> dict[str, Any]:
    out = {}
    for terrain, cell in report.terrains.items():
        rows = {}
        for speed, rate in cell.success_rate.items():
            low, high = (cell.success_interval or {}).get(speed, (None, None))
            fall = (cell.fall_rates or {}).get(speed)
            rows[speed] = {
                "success_rate": rate, "success_low": low, "success_high": high,
                **({} if fall is None else {
                    "falls_per_100m": fall.per_100m, "falls_per_100m_low": fall.low_per_100m,
                    "falls_per_100m_high": fall.high_per_100m, "p_all_of_five": fall.p_all_of_five,
                }),
            }  # fmt: skip
        out[terrain] = {
            "max_safe_speed_mps": cell.max_safe_speed_mps,
            "paper_max_safe_speed_mps": PAPER_MAX_SAFE_SPEED_MPS.get(terrain),
            "speeds": rows,
        }
    return out


def _field_figures(report: FieldReport) -> list[dict[str, Any]]:
    rows = []
    for field in report.fields:
        for policy in report.policies:
            runs = [r for r in report.runs if r.field == field and r.policy == policy]
            reached = sum(r.reached for r in runs)
            ci = wilson(reached, len(runs))
            rows.append(
                {
                    "field": field,
                    "policy": policy,
                    "runs": len(runs),
                    "reached": reached,
                    "reached_low": round(ci.low, 4),
                    "reached_high": round(ci.high, 4),
                    "time_s": round(sum(r.time_s for r in runs) / len(runs), 2),
                    "failures": sum(r.failures for r in runs),
                }
            )
    return rows


def format_suite(data: dict[str, Any]) -> str:
    """The suite's Markdown: its version, then one table per part."""
    from semloco.policies import display_name

    figures = data["figures"]
    lines = [f"# Suite {data['suite']} ({data['version']})", "", data["description"], ""]
    if data.get("parts_missing"):
        lines += [f"**Partial result**: the parts {data['parts_missing']} were not run.", ""]
    for trail, rows in figures.get("trail", {}).items():
        lines += [f"## {trail}", "", _trail_table(trail, rows), ""]
    if "unseen" in figures:
        lines += ["## Unseen trails", "", markdown_table(
            ["trail", "policy", "mean speed (m/s)", "failures", "paper (m/s)"],
            [[r["trail"], display_name(r["policy"]), f"{r['mean_speed_mps']:.2f}", r["failures"],
              "—" if r["paper_mean_speed_mps"] is None else f"{r['paper_mean_speed_mps']:.2f}"]
             for r in figures["unseen"]],
        ), ""]  # fmt: skip
    if "sweep" in figures:
        lines += ["## Sweep", "", markdown_table(
            ["class", "speed (m/s)", "success (Wilson 95 %)", "falls per 100 m (95 %)", "safe speed",
             "paper's safe speed"],
            [[terrain, speed, f"{c['success_rate']:.2f} ({c['success_low']:.2f} to {c['success_high']:.2f})",
              "—" if "falls_per_100m" not in c else
              f"{c['falls_per_100m']:.2f} ({c['falls_per_100m_low']:.2f} to {c['falls_per_100m_high']:.2f})",
              cell["max_safe_speed_mps"],
              "—" if cell.get("paper_max_safe_speed_mps") is None else cell["paper_max_safe_speed_mps"]]
             for terrain, cell in figures["sweep"].items() for speed, c in cell["speeds"].items()],
        ), ""]  # fmt: skip
    if "field" in figures:
        lines += ["## Fields", "", markdown_table(
            ["field", "policy", "reached (Wilson 95 %)", "mean time (s)", "failures"],
            [[r["field"], display_name(r["policy"]),
              f"{r['reached']}/{r['runs']} ({r['reached_low']:.2f} to {r['reached_high']:.2f})",
              f"{r['time_s']:.1f}", r["failures"]] for r in figures["field"]],
        ), ""]  # fmt: skip
    return "\n".join(lines)


def _trail_table(trail: str, rows: list[dict[str, Any]]) -> str:
    from semloco.policies import display_name

    paper = Path(trail).stem == "paper_test_trail"  # the paper's numbers are for it alone

    def paper_cells(r: dict[str, Any]) -> list[Any]:
        if not paper or r["paper_failures"] is None:
            return ["—", "—"]
        return [r["paper_time_min"] or "∞", r["paper_failures"]]

    return markdown_table(
        ["policy", "time (min, 95 %)", "failures", "per km (95 %)", "paper time", "paper failures"],
        [
            [
                display_name(r["policy"]) + (" (privileged)" if r["privileged"] else ""),
                _time(r),
                r["failures"],
                _per_km(r),
                *paper_cells(r),
            ]
            for r in rows
        ],
    )


def _time(row: dict[str, Any]) -> str:
    """The mean time with its interval; ∞ where a run stopped before the end (its failure budget
    spent), as the paper writes it."""
    if row.get("completed", row["runs"]) < row["runs"]:
        return (
            f"∞ ({row['runs'] - row['completed']}/{row['runs']} stopped, at ≥ {row['reached_m_min']:.0f} m)"
        )
    return f"{row['time_min']:.2f} ({row['time_min_low']:.2f} to {row['time_min_high']:.2f})"


def _per_km(row: dict[str, Any]) -> str:
    if row["failures_per_km"] is None:
        return "—"
    low, high = row["failures_per_km_low"], row["failures_per_km_high"]
    return f"{row['failures_per_km']:.2f} ({low:.2f} to {high:.2f})"
