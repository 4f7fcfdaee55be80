"""The safety sweep's report: its tables (Markdown, CSV), its figure and its files.

`semloco.bench.sweep` runs the sweep and builds a `SweepReport`; this module only formats one,
so a stored report can be drawn again without running anything.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from semloco.bench.report import csv_text, markdown_table, profile_note, steering_note, write_report
from semloco.bench.results import FallRate, SweepCell, SweepReport

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _failures_text(cell: SweepCell) -> str:
    """The failure kinds of a cell, a fall with its causes: ``"fall (2 bump, 1 slip), stuck"``."""
    causes = ", ".join(f"{n} {c}" for c, n in (cell.fall_causes or {}).items())
    kinds = [f"fall ({causes})" if k == "fall" and causes else k for k in cell.failures]
    return ", ".join(kinds) or "-"


def format_sweep(report: SweepReport) -> str:
    """The success-rate table: one row per class, one column per speed (Markdown)."""
    speeds = report.speeds_mps
    header = ["terrain", *(f"{s:g} m/s" for s in speeds), "max safe (m/s)", "failures"]
    rows = [
        [
            name,
            *(f"{cell.rate(s):.0%}" for s in speeds),
            f"{cell.max_safe_speed_mps:g}",
            _failures_text(cell),
        ]
        for name, cell in report.terrains.items()
    ]
    return markdown_table(header, rows)


# the paper's per-terrain safety facts (Fig. 5): the fastest fixed skill that never failed
PAPER_MAX_SAFE_SPEED_MPS = {"asphalt": 1.25, "rock": 0.5}


def sweep_csv(report: SweepReport) -> str:
    """One CSV line per trial; a last ``cause`` column once any trial has a fall cause."""
    header = ["terrain", "speed_mps", "trial", "success", "failure", "x_m", "time_s"]
    rows = [
        [r.terrain, r.speed_mps, r.trial, r.success, r.failure or "", f"{r.x_m:.3f}", f"{r.time_s:.2f}"]
        for r in report.runs
    ]
    if any(r.cause for r in report.runs):  # sweeps stored before causes were kept read as they were
        header.append("cause")
        rows = [[*row, r.cause or ""] for row, r in zip(rows, report.runs, strict=True)]
    return csv_text(header, rows, line_end="\n")


def sweep_markdown(report: SweepReport) -> str:
    """The report's Markdown: the success-rate table, then safe speeds (ours, paper's) and the
    learned policy's mean speed per class."""
    learned = report.learned or {}
    rows = []
    for name, cell in report.terrains.items():
        paper = PAPER_MAX_SAFE_SPEED_MPS.get(name)
        lv = learned[name].mean_speed_mps if name in learned else None
        rows.append(
            [
                name,
                f"{cell.max_safe_speed_mps:g}",
                "—" if paper is None else paper,
                "—" if lv is None else f"{lv:.2f}",
            ]
        )
    header = ["terrain", "max safe, ours (m/s)", "max safe, paper (m/s)", "learned policy's mean speed (m/s)"]
    lines = [
        f"Safe-speed sweep{profile_note(report.profile)}{steering_note(report.steering)}: success rate "
        f"over {report.trials} trials per cell (a trial succeeds "
        "when the robot crosses the class's stretch without a failure).",
        "",
        format_sweep(report),
        "",
        markdown_table(header, rows),
        *_fall_rate_lines(report),
    ]
    return "\n".join(lines) + "\n"


def _fall_rate_lines(report: SweepReport) -> list[str]:
    """A long-course sweep's failures per 100 m with their intervals, and P(5/5)."""
    cells = {n: c for n, c in report.terrains.items() if c.fall_rates}
    if not cells:
        return []
    speeds = report.speeds_mps
    rows = [[name, *(_rate_text(cell.fall_rates[str(s)]) for s in speeds)] for name, cell in cells.items()]
    trial_m = next(iter(next(iter(cells.values())).fall_rates.values())).trial_m
    return [
        "",
        f"Failures per 100 m [exact 95 % Poisson interval], over {report.distance_m:g} m of the class per "
        f"cell in {report.trials} trials on fresh terrain, the robot put back after each; then the "
        f"chance that five trials of {trial_m:g} m all succeed:",
        "",
        markdown_table(["terrain", *(f"{s:g} m/s" for s in speeds)], rows),
    ]


def _rate_text(rate: FallRate) -> str:
    return (
        f"{rate.per_100m:.2g} [{rate.low_per_100m:.2g}, {rate.high_per_100m:.2g}] ({rate.failures}); "
        f"P(5/5) {rate.p_all_of_five:.2f}"
    )


def sweep_figure(report: SweepReport) -> Figure:
    """The report's figure (the paper's Fig. 6 layout): success rate against commanded speed per
    class, the paper's safe speeds (`PAPER_MAX_SAFE_SPEED_MPS`) and, where measured, the
    learned policy's mean speed marked (`semloco.bench.figures.sweep_success_figure`)."""
    from semloco.bench.figures import sweep_success_figure

    return sweep_success_figure(report, PAPER_MAX_SAFE_SPEED_MPS)


def write_sweep_report(report: SweepReport, out: Path) -> None:
    """``sweep.json``, ``sweep.csv``, ``sweep.md``, ``sweep.png`` and ``sweep.svg`` in ``out``."""
    write_report(
        out,
        "sweep",
        report.to_json(),
        csv=sweep_csv(report),
        markdown=sweep_markdown(report),
        picture=sweep_figure(report),
    )
