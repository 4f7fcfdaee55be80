"""``semloco bench unseen``: the paper's unseen-trail experiment (Appendix, Table 3).

The paper walked its learned policy on four outdoor trails that no demonstration had seen
and reported the average speed on each: dirt 0.59, mixed 0.74, asphalt 0.94 and mud
0.59 m/s (0.45, 0.41, 0.2 and 0.51 km). `UNSEEN_TRAILS` names our four: ``envs/trails/unseen_*``,
80 m each with the classes of the paper's trail of that name, used for neither the
demonstrations (``mixed_train_*``, ``mixed_val``) nor the calibration (the class courses),
and walked on the evaluation seeds like every trail benchmark.

Each trail is one `semloco.bench.trail.run_trail_bench` into ``out/<trail>/`` (its runs are
stored there and reused, so an interrupted bench resumes); the report (``out/unseen.json``
and ``.md``) has one `UnseenRow` per trail and policy beside the paper's figure.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from semloco.bench.report import looks_note, markdown_table, profile_note, steering_note, write_report
from semloco.bench.results import TrailReport, UnseenReport, UnseenRow
from semloco.robot.profiles import DEFAULT_PROFILE

if TYPE_CHECKING:
    from semloco.control import ControllerConfig

# trail → (the paper's terrain type, its length in km, its average speed in m/s)
UNSEEN_TRAILS = {
    "unseen_dirt": ("Dirt", 0.45, 0.59),
    "unseen_mixed": ("Mixed", 0.41, 0.74),
    "unseen_asphalt": ("Asphalt", 0.2, 0.94),
    "unseen_mud": ("Mud", 0.51, 0.59),
}


def unseen_rows(reports: dict[str, TrailReport]) -> tuple[UnseenRow, ...]:
    """One row per trail (in the given order) and policy, from each trail's report."""
    rows = []
    for trail, report in reports.items():
        paper = UNSEEN_TRAILS.get(Path(trail).stem)
        for policy in dict.fromkeys(r.policy for r in report.runs):
            rs = [r for r in report.runs if r.policy == policy]
            speeds = np.array([r.mean_speed_mps for r in rs])
            terrains: dict[str, list[float]] = {}
            for r in rs:
                for k, v in r.speed_by_terrain_mps.items():
                    terrains.setdefault(k, []).append(v)
            rows.append(
                UnseenRow(
                    trail=trail,
                    policy=policy,
                    runs=len(rs),
                    length_m=rs[0].trail_length_m,
                    mean_speed_mps=round(float(speeds.mean()), 3),
                    mean_speed_std_mps=round(float(speeds.std()), 3),
                    failures_total=int(sum(r.failures for r in rs)),
                    speed_by_terrain_mps={k: round(float(np.mean(v)), 3) for k, v in terrains.items()},
                    paper_terrain=None if paper is None else paper[0],
                    paper_length_km=None if paper is None else paper[1],
                    paper_mean_speed_mps=None if paper is None else paper[2],
                )
            )
    return tuple(rows)


def run_unseen_bench(
    policies: list[str],
    trails: Sequence[str] = tuple(UNSEEN_TRAILS),
    repeats: int = 3,
    workers: int = 1,
    out: Path | str | None = None,
    progress=None,
    ray_address: str | None = None,
    profile: str = DEFAULT_PROFILE,
    steering: str = "operator",
    controller_config: ControllerConfig | None = None,
    inline: bool | None = None,
    max_failures: int = 50,
    max_episode_s: float | None = None,
    looks: str = "plain",
) -> UnseenReport:
    """Every policy × ``repeats`` seeds on each trail; with ``out``, each trail's runs and
    report go to ``out/<trail>/`` (resumable) and the summary to ``out/unseen.{json,md}``.
    ``steering``: who steers (`semloco.bench.trail.STEERING`); ``controller_config``: the
    controller's settings (None: the env's defaults), part of every stored run's key as in
    `semloco.bench.trail.run_trail_bench`; ``policies``, ``inline``, ``max_failures``,
    ``max_episode_s`` and ``looks`` (the camera's range of looks) as there."""
    from semloco.bench.trail import run_trail_bench
    from semloco.terrain import load_trail

    if not trails:
        raise ValueError("no trails given")
    for trail in trails:
        load_trail(trail)  # every unknown trail fails here, before any walking
    started = time.perf_counter()
    reports = {
        trail: run_trail_bench(
            policies,
            trail,
            repeats,
            workers,
            None if out is None else Path(out) / Path(trail).stem,
            progress,
            max_failures,
            max_episode_s,
            ray_address=ray_address,
            profile=profile,
            steering=steering,
            controller_config=controller_config,
            inline=inline,
            looks=looks,
        )
        for trail in trails
    }
    report = UnseenReport(
        profile=profile,
        steering=steering,
        looks=None if looks == "plain" else looks,
        repeats=repeats,
        rows=unseen_rows(reports),
        wall_s=round(time.perf_counter() - started, 1),
    )
    if out is not None:
        from semloco.bench.figures import unseen_speeds_figure
        from semloco.policies import display_name

        write_report(
            Path(out),
            "unseen",
            report.to_json(),
            markdown=format_unseen(report),
            picture=unseen_speeds_figure(report, label=display_name),
        )
    return report


def format_unseen(report: UnseenReport) -> str:
    """The report's Markdown: mean speed per trail beside the paper's Table 3."""
    from semloco.policies import display_name

    def paper(row: UnseenRow) -> str:
        if row.paper_mean_speed_mps is None:
            return "—"
        return f"{row.paper_mean_speed_mps:.2f} ({row.paper_terrain}, {row.paper_length_km:g} km)"

    table = markdown_table(
        ["trail", "policy", "length (m)", "mean speed (m/s)", "failures", "paper (m/s)"],
        [
            [
                r.trail,
                display_name(r.policy),
                f"{r.length_m:g}",
                f"{r.mean_speed_mps:.2f} ± {r.mean_speed_std_mps:.2f}",
                r.failures_total,
                paper(r),
            ]
            for r in report.rows
        ],
    )
    by_terrain = markdown_table(
        ["trail", "policy", "mean speed by terrain class (m/s)"],
        [
            [
                r.trail,
                display_name(r.policy),
                ", ".join(f"{k} {v:.2f}" for k, v in r.speed_by_terrain_mps.items()),
            ]
            for r in report.rows
        ],
    )
    head = (
        f"Unseen trails{profile_note(report.profile)}{looks_note(report.looks)}"
        f"{steering_note(report.steering)}, "
        f"{report.repeats} seed(s) of the evaluation "
        "range per trail and policy; failures over all seeds."
    )
    return f"{head}\n\n{table}\n\n{by_terrain}\n"
