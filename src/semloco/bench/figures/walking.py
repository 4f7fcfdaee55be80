"""Figures of the walking benchmarks: the safe-speed sweep, trail paths, unseen-trail speeds,
controller cost."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from semloco.bench.figures.base import new_figure, terrain_colors
from semloco.bench.results import SweepReport, TrailReport, UnseenReport

_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h", "p")
_LINESTYLES = ("-", "--", "-.", (0, (5, 1, 1, 1)))

# one marker per failure cause (`semloco.sim.failures.FAILURE_KINDS`, and the sweep's too_slow)
FAILURE_MARKERS = {
    "fall": ("X", "#d62728"),
    "stuck": ("s", "#ff7f0e"),
    "off_trail": ("v", "#9467bd"),
    "off_field": ("^", "#9467bd"),
    "link": ("D", "#7f7f7f"),
    "too_slow": ("o", "#8c564b"),
}


def sweep_success_figure(
    report: SweepReport, paper_max_safe_speed_mps: Mapping[str, float] | None = None
) -> Figure:
    """Success rate against commanded speed, one line per terrain class (the paper's Fig. 6).

    Parameters
    ----------
    report : SweepReport
        The sweep; its ``learned`` mean speed per class, where measured, is a star on the
        class's line.
    paper_max_safe_speed_mps : mapping, optional
        The paper's fastest safe speed per class, drawn as a dotted vertical line in the
        class's colour.

    Returns
    -------
    matplotlib.figure.Figure
        One axes: x commanded speed (m/s), y success rate (%), a legend naming the classes.
    """
    paper = dict(paper_max_safe_speed_mps or {})
    learned = report.learned or {}
    colors = terrain_colors(report.terrains)
    speeds = np.asarray(report.speeds_mps, float)
    long = any(cell.fall_rates for cell in report.terrains.values())
    fig = new_figure(13.0 if long else 8.0, 4.8)
    ax = fig.add_subplot(1, 2 if long else 1, 1)
    n = len(report.terrains)
    for i, (name, cell) in enumerate(report.terrains.items()):
        rates = 100.0 * np.array([cell.rate(s) for s in report.speeds_mps])
        # classes often share a rate (all 100 %): each later one smaller, on top, so all show
        size = 13.0 - 8.0 * i / max(n - 1, 1)
        style = {"color": colors[name], "marker": _MARKERS[i % len(_MARKERS)], "ms": size, "mec": "black"}
        ax.plot(speeds, rates, linestyle=_LINESTYLES[i % len(_LINESTYLES)], mew=0.5, label=name, **style)
        if name in learned and np.isfinite(learned[name].mean_speed_mps):
            v = learned[name].mean_speed_mps
            ax.plot(v, np.interp(v, speeds, rates), "*", ms=16, mec="black", color=colors[name], zorder=5)
        if name in paper:
            ax.axvline(paper[name], color=colors[name], linestyle=":", linewidth=2)
            ax.annotate(
                f"paper: {name} ≤ {paper[name]:g} m/s",
                (paper[name], 2),
                rotation=90,
                fontsize=8,
                ha="right",
                va="bottom",
            )
    extra = []
    if paper:
        extra.append(Line2D([], [], color="0.3", linestyle=":", linewidth=2, label="paper's max safe speed"))
    if any(np.isfinite(c.mean_speed_mps) for c in learned.values()):
        extra.append(
            Line2D(
                [],
                [],
                color="0.6",
                marker="*",
                ms=12,
                mec="black",
                ls="",
                label="learned policy's mean speed",
            )
        )
    handles, _ = ax.get_legend_handles_labels()
    fig.legend(
        handles=handles + extra, loc="outside right upper", title="terrain", fontsize=8, markerscale=0.7
    )
    ax.set_xlabel("commanded speed (m/s)")
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(-5, 105)
    ax.set_xticks(speeds)
    ax.grid(alpha=0.3)
    sh = "" if report.swing_height_m is None else f", swing height {report.swing_height_m:g} m"
    robot = "" if report.profile is None else f", robot {report.profile!r}"
    ax.set_title(f"Safe-speed sweep: {report.trials} trials per cell{sh}{robot}", fontsize=10)
    if long:
        _fall_rate_axes(fig.add_subplot(1, 2, 2), report, colors)
    return fig


def _fall_rate_axes(ax, report: SweepReport, colors: Mapping[str, str]) -> None:
    """Beside the success rates: each class's failures per 100 m with their 95 % interval, on a
    log axis (a cell without failures at its interval's upper end, marked ▽)."""
    speeds = np.asarray(report.speeds_mps, float)
    cells = [(n, c) for n, c in report.terrains.items() if c.fall_rates]
    for i, (name, cell) in enumerate(cells):
        rates = [cell.fall_rates[str(s)] for s in report.speeds_mps]
        x = speeds + 0.02 * (i - (len(cells) - 1) / 2)  # side by side, so the bars do not overlap
        seen = np.array([r.failures > 0 for r in rates])
        mid = np.array([r.per_100m for r in rates])
        low = np.array([r.low_per_100m for r in rates])
        high = np.array([r.high_per_100m for r in rates])
        ax.errorbar(
            x[seen], mid[seen], yerr=[mid[seen] - low[seen], high[seen] - mid[seen]], color=colors[name],
            marker="o", ms=5, capsize=3, lw=1, ls=":",
        )  # fmt: skip
        ax.plot(x[~seen], high[~seen], "v", color=colors[name], ms=7, mec="black", mew=0.5)
    ax.set_yscale("log")
    ax.set_xlabel("commanded speed (m/s)")
    ax.set_ylabel("failures per 100 m (95 % interval; ▽ none seen: upper bound)")
    ax.set_xticks(speeds)
    ax.grid(alpha=0.3, which="both")
    ax.set_title(f"Fall rate over {report.distance_m:g} m per cell", fontsize=10)


def trail_paths_figure(report: TrailReport, label: Callable[[str], str] = str) -> Figure:
    """Every run's path along the trail: one row per run (policy and seed), the trail's terrain
    classes as coloured bands, failures marked by cause.

    Parameters
    ----------
    report : TrailReport
        The trail benchmark's report; its trail must load (`semloco.terrain.load_trail`).
    label : callable
        A policy spec's row label (e.g. `semloco.policies.display_name`).

    Returns
    -------
    matplotlib.figure.Figure
        One axes per run (x distance along the trail in m, y lateral position in m), each titled
        with its policy and seed, and one legend of the terrain classes and failure causes.
    """
    from semloco.terrain import load_trail

    trail = load_trail(report.trail)
    colors = terrain_colors(trail.terrains())
    runs = report.runs
    fig = new_figure(10.0, 1.2 + 1.0 * len(runs))
    axes = fig.subplots(len(runs), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    reach = max([1.0] + [abs(y) for r in runs for y in r.path.y_m])
    kinds = []
    for ax, run in zip(axes, runs, strict=True):
        for k, seg in enumerate(trail.segments):
            start = trail.segment_start(k)
            ax.axvspan(start, start + seg.length_m, color=colors[seg.terrain], alpha=0.35, linewidth=0)
        x, y = np.asarray(run.path.x_m), np.asarray(run.path.y_m)
        ax.plot(x, y, color="black", linewidth=1.0)
        for f in run.failure_log:
            marker, color = FAILURE_MARKERS.get(f.kind, ("o", "black"))
            near = int(np.argmin(np.abs(x - f.x_m)))  # x need not grow monotonically: nearest point
            ax.plot(f.x_m, y[near], marker=marker, color=color, ms=8, mec="black", mew=0.5, ls="")
            kinds.append(f.kind)
        failures = f", {run.failures} failure{'' if run.failures == 1 else 's'}"
        ax.set_title(f"{label(run.policy)} · seed {run.seed}{failures}", loc="left", fontsize=9)
        ax.set_ylabel("y (m)")
        ax.set_ylim(-1.15 * reach, 1.15 * reach)
    axes[-1].set_xlabel("distance along the trail (m)")
    axes[-1].set_xlim(0.0, trail.length_m)
    handles = [Patch(color=c, alpha=0.5, label=name) for name, c in colors.items()]
    handles.append(Line2D([], [], color="black", label="walked path"))
    for kind in dict.fromkeys(kinds):
        marker, color = FAILURE_MARKERS.get(kind, ("o", "black"))
        handles.append(
            Line2D([], [], marker=marker, color=color, mec="black", ls="", label=f"failure: {kind}")
        )
    fig.legend(handles=handles, loc="outside upper center", ncols=min(len(handles), 6), fontsize=8)
    return fig


def perf_tracking_figure(report: Mapping) -> Figure:
    """``semloco bench perf``'s speed tracking: measured (and estimated) against commanded speed,
    and the tracking error, per commanded speed.

    ``report`` is the JSON object `semloco.bench.perf.run_perf` returns. Two axes: speeds
    (m/s) with the ideal line, and tracking error (%).
    """
    rows = report["speeds"]
    cmd = np.array([s["commanded_mps"] for s in rows], float)
    fig = new_figure(8.0, 3.6)
    speed_ax, error_ax = fig.subplots(1, 2)
    lim = (0.0, 1.1 * max(cmd.max(), *(s["mean_speed_mps"] for s in rows)))
    speed_ax.plot(lim, lim, color="0.6", linestyle="--", label="ideal (measured = commanded)")
    speed_ax.plot(cmd, [s["mean_speed_mps"] for s in rows], "o-", label="measured (ground truth)")
    speed_ax.plot(cmd, [s["estimated_speed_mps"] for s in rows], "s--", label="controller's estimate")
    speed_ax.set_xlabel("commanded speed (m/s)")
    speed_ax.set_ylabel("forward speed (m/s)")
    speed_ax.set_xlim(*lim)
    speed_ax.set_ylim(*lim)
    speed_ax.legend(fontsize=8)
    error_ax.bar(cmd, [s["tracking_error_pct"] for s in rows], width=0.08, color="tab:blue")
    error_ax.axhline(0.0, color="black", linewidth=0.8)
    error_ax.set_xlabel("commanded speed (m/s)")
    error_ax.set_ylabel("tracking error (%)")
    for ax in (speed_ax, error_ax):
        ax.grid(alpha=0.3)
    fig.suptitle(f"Speed tracking on flat ground{_robot(report)}", fontsize=10)
    return fig


def perf_timing_figure(report: Mapping) -> Figure:
    """``semloco bench perf``'s cost: the controller tick's median and p99 time per commanded
    speed against the control period, and the closed loop's real-time factor.

    ``report`` is the JSON object `semloco.bench.perf.run_perf` returns. Two axes: tick time
    (ms), real-time factor (sim s / wall s).
    """
    from semloco.control.controller_config import ControllerConfig

    rows = report["speeds"]
    cmd = np.array([s["commanded_mps"] for s in rows], float)
    period_ms = 1e3 * ControllerConfig().control_dt_s
    fig = new_figure(8.0, 3.6)
    tick_ax, rtf_ax = fig.subplots(1, 2)
    tick_ax.plot(cmd, [s["tick_ms_median"] for s in rows], "o-", label="median")
    tick_ax.plot(cmd, [s["tick_ms_p99"] for s in rows], "^--", label="99th percentile")
    tick_ax.axhline(period_ms, color="tab:red", linestyle=":", label=f"control period ({period_ms:g} ms)")
    tick_ax.set_ylim(bottom=0.0)
    tick_ax.set_xlabel("commanded speed (m/s)")
    tick_ax.set_ylabel("controller tick (ms)")
    tick_ax.legend(fontsize=8)
    rtf_ax.plot(cmd, [s["realtime_factor"] for s in rows], "o-", color="tab:green")
    rtf_ax.axhline(1.0, color="0.5", linestyle="--", label="real time")
    rtf_ax.set_ylim(bottom=0.0)
    rtf_ax.set_xlabel("commanded speed (m/s)")
    rtf_ax.set_ylabel("real-time factor (sim s / wall s)")
    rtf_ax.legend(fontsize=8)
    for ax in (tick_ax, rtf_ax):
        ax.grid(alpha=0.3)
    machine = report.get("machine", {})
    where = f" on {machine['processor']}, {machine['cpu_count']} CPUs" if machine else ""
    fig.suptitle(f"Controller cost (MPC every tick){where}{_robot(report)}", fontsize=10)
    return fig


def _robot(report: Mapping) -> str:
    return f", robot {report['profile']!r}" if report.get("profile") else ""


def unseen_speeds_figure(report: UnseenReport, label: Callable[[str], str] = str) -> Figure:
    """``semloco bench unseen``'s figure: each policy's mean speed per trail (± std over seeds,
    failures written above the bar) beside the paper's average speed on its trail of that type
    (Appendix, Table 3); ``label`` names a policy spec in the legend (e.g.
    `semloco.policies.display_name`)."""
    trails = list(dict.fromkeys(r.trail for r in report.rows))
    policies = list(dict.fromkeys(r.policy for r in report.rows))
    fig = new_figure(max(5.0, 1.5 * len(trails) + 2.0), 3.6)
    ax = fig.subplots()
    width = 0.8 / (len(policies) + 1)
    x = np.arange(len(trails))
    for i, policy in enumerate(policies):
        rows = {r.trail: r for r in report.rows if r.policy == policy}
        speeds = [rows[t].mean_speed_mps if t in rows else np.nan for t in trails]
        errors = [rows[t].mean_speed_std_mps if t in rows else 0.0 for t in trails]
        bars = ax.bar(x + i * width, speeds, width, yerr=errors, capsize=3, label=label(policy))
        for bar, t in zip(bars, trails, strict=True):
            if t in rows:
                n = rows[t].failures_total
                ax.annotate(
                    f"{n} fail.",
                    (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                    xytext=(0, 6),
                    textcoords="offset points",
                    ha="center",
                    fontsize=7,
                )
    paper = {r.trail: r.paper_mean_speed_mps for r in report.rows}
    ax.bar(
        x + len(policies) * width,
        [paper[t] if paper[t] is not None else np.nan for t in trails],
        width,
        color="0.7",
        hatch="//",
        label="paper (real A1)",
    )
    labels = {r.trail: r.paper_terrain or r.trail for r in report.rows}
    ax.set_xticks(x + width * len(policies) / 2, [f"{labels[t]}\n({t})" for t in trails], fontsize=8)
    ax.set_ylabel("mean speed (m/s)")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(
        f"Unseen trails: mean speed, {report.repeats} seed(s){_robot(report.to_json())}", fontsize=10
    )
    return fig
