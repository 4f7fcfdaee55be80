"""``semloco bench trail``: skill policies walk a trail; traversal time, failures, speeds, energy.

Each run is one policy on one trail instance. A run's ``seed`` ``k`` picks the terrain instance
(terrain seed ``EVALUATION.seed(k)`` = 2 000 000 000 + k, from the evaluation range of
`semloco.terrain.seeds`, which no demonstration walks: bumps, texture images and the variant
each segment shows; the run stores it as ``terrain_seed``), seeds ``env.reset`` (the robot's
random stream: its sensor noise, none on a noise-free robot) and the demonstrator policy's
draws. Every policy steers from the robot's odometry (`semloco.policies`); the run is judged
by the simulator's ground truth (``x_m``, ``time_s``, failures). As in the paper's
experiments, a failed robot is put back on its feet where it failed and goes on
(`RecoverFromFailures`); a run reports its traversal
time, its failures (with where and why), its mean speed over each terrain class, and the motor
work Σ|τ·q̇|·dt. Runs are independent: ``workers`` runs them in local processes, and a
finished run's JSON in ``out/runs/`` is reused, so an interrupted benchmark resumes; results
do not depend on the number of workers. A stored run is reused only for the same policy (and
the same contents of its checkpoint), trail physics, robot profile, steering, failure rule and
controller settings (`TrailRun`).
"""

from __future__ import annotations

import re
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from semloco.bench.report import (
    csv_text,
    markdown_table,
    profile_note,
    profile_suffix,
    steering_note,
    write_report,
)
from semloco.bench.results import TrailPath, TrailReport, TrailResult, TrailSummary
from semloco.bench.runner import controller_for_runs, physics_digest, run_specs, spec_fields
from semloco.bench.stats import PER_M, poisson_rate
from semloco.bench.steering import STEERING, operator_steers
from semloco.policies import display_name, make_policy, policy_info
from semloco.robot.profiles import DEFAULT_PROFILE, robot_profile
from semloco.sim.failures import SLIP_LOOKBACK_S, SLIP_SPEED_MPS, Failure
from semloco.terrain.seeds import EVALUATION

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from semloco.control import ControllerConfig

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


@dataclass(frozen=True)
class TrailRun:
    """One run of the trail benchmark; its fields are its stored key (`spec_fields`)."""

    policy: str
    trail: str
    seed: int
    physics: str = ""  # digest of the trail's terrain classes (incl. their safe speeds)
    checkpoint: str = ""  # digest of the policy's checkpoint file, if it has one
    terrain_seed: int | None = None  # None: the evaluation range's seed of ``seed``
    profile: str = DEFAULT_PROFILE  # the simulated robot (`semloco.robot.profiles`)
    steering: str = "operator"  # who steers (`STEERING`)
    controller: ControllerConfig | None = None  # None: the env's default (`controller_for_runs`)

    def __post_init__(self):
        if self.terrain_seed is None:
            object.__setattr__(self, "terrain_seed", EVALUATION.seed(self.seed))
        object.__setattr__(self, "controller", controller_for_runs(self.controller))
        if self.steering not in STEERING:
            raise ValueError(f"steering must be one of {STEERING}, got {self.steering!r}")

    @property
    def slug(self) -> str:
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", self.policy.replace("/", "_"))[-80:]
        return f"{name}-{Path(self.trail).stem}{profile_suffix(self.profile)}-seed{self.seed}"


def trail_runs(
    policies: Sequence[str],
    trail: str,
    repeats: int = 1,
    profile: str = DEFAULT_PROFILE,
    steering: str = "operator",
    controller_config: ControllerConfig | None = None,
) -> list[TrailRun]:
    """Every policy × ``repeats`` seeds on ``trail`` as run specs, with the digests they are
    stored by: a run walked with other terrain physics, another checkpoint under the same file
    name or other controller settings is walked again, not reused."""
    checkpoints = {p: policy_info(p).checkpoint_digest() for p in policies}
    physics = physics_digest(trail)
    controller = controller_for_runs(controller_config)
    return [
        TrailRun(
            p, trail, seed, physics, checkpoints[p], profile=profile, steering=steering, controller=controller
        )
        for p in policies
        for seed in range(repeats)
    ]


def run_one(run: TrailRun, max_failures: int = 50, max_episode_s: float | None = None) -> TrailResult:
    """Walk ``run.trail`` with ``run.policy``; the run's result (see the module docstring)."""
    from semloco.envs import make_terrain_env
    from semloco.envs.tasks import TRAIL_END_MARGIN_M
    from semloco.envs.wrappers import RecoverFromFailures

    policy = make_policy(run.policy, seed=run.seed)
    # a policy that reads no image gets none: the frame is most of a step's cost outside the
    # controller, and the physics does not depend on rendering
    base = make_terrain_env(
        trail=run.trail,
        action_mode="skill",
        terrain_seed=run.terrain_seed,
        camera=policy.needs_image,
        image_size=policy.image_size,
        max_episode_s=max_episode_s,
        profile=run.profile,
        controller_config=run.controller,
    )
    env = RecoverFromFailures(base, max_failures=max_failures)
    t0 = time.perf_counter()
    try:
        obs, info = env.reset(seed=run.seed)
        policy.reset(env)
        xs, ys, terrains, speeds, energy = [info["x_m"]], [info["y_m"]], [], [], 0.0
        commands = []
        done = False
        while not done:
            action = policy(obs, info)
            if run.steering == "operator":
                action = operator_steers(action, base.robot.privileged_state())
            commands.append(float(action[0]))
            obs, _, terminated, truncated, info = env.step(action)
            xs.append(info["x_m"])
            ys.append(info["y_m"])
            terrains.append(info["terrain"])
            speeds.append(info["speed_mps"])
            energy += info["energy_j"]
            done = terminated or truncated
        end_x = info["x_m"]
        reached = end_x >= base.task.trail.length_m - TRAIL_END_MARGIN_M  # where the env truncates
        failures = info["failure_log"]
        time_s = info["time_s"]
    finally:
        env.close()
    dt = base.timing.skill_dt_s
    per_terrain = {}
    terr = np.array(terrains)
    for name in dict.fromkeys(terrains):
        sel = terr == name
        per_terrain[name] = round(float(np.mean(np.array(speeds)[sel])), 4)
    keep = np.unique(np.linspace(0, len(xs) - 1, min(len(xs), 600)).round().astype(int))
    return TrailResult(
        **spec_fields(run),
        trail_length_m=base.task.trail.length_m,
        completed=bool(reached),
        traversal_time_s=round(float(time_s), 2),
        failures=len(failures),
        failure_log=tuple(Failure.from_json(f) for f in failures),
        mean_speed_mps=round(float((end_x - xs[0]) / max(time_s, dt)), 4),
        mean_command_mps=round(float(np.mean(commands)), 4),
        speed_by_terrain_mps=per_terrain,
        energy_j=round(energy, 1),
        path=TrailPath(x_m=tuple(round(xs[i], 3) for i in keep), y_m=tuple(round(ys[i], 3) for i in keep)),
        wall_s=round(time.perf_counter() - t0, 1),
    )


def run_trail_bench(
    policies: list[str],
    trail: str = "paper_test_trail",
    repeats: int = 1,
    workers: int = 1,
    out: Path | str | None = None,
    progress=None,
    max_failures: int = 50,
    max_episode_s: float | None = None,
    ray_address: str | None = None,
    profile: str = DEFAULT_PROFILE,
    steering: str = "operator",
    controller_config: ControllerConfig | None = None,
) -> TrailReport:
    """Every policy × ``repeats`` seeds on ``trail``; returns the report (runs + summary table).

    ``profile`` is the simulated robot (`semloco.robot.profiles`: ``"a1"``, the real one's
    actuators and sensing, or ``"ideal"``); ``steering`` who steers (`STEERING`);
    ``controller_config`` the controller's settings (None: the env's defaults). All three are
    part of every stored run's key (`trail_runs`).

    ``ray_address`` (``"auto"``, ``"local"`` or ``"ray://HOST:PORT"``) runs the runs as Ray tasks
    instead of local processes (``pip install 'semloco[ray]'``); each run is the same function
    with the same seed, so the numbers do not depend on where it ran.

    Policies and the trail are checked before any walking. With ``out``, each run's JSON is
    stored in ``out/runs/`` and reused when present (resume).
    """
    from semloco.terrain import load_trail

    if repeats < 1 or workers < 1:
        raise ValueError(f"repeats and workers must be ≥ 1, got {repeats}, {workers}")
    load_trail(trail)  # an unknown trail fails here
    robot_profile(profile)  # an unknown profile too (an unknown steering: building the specs)
    for spec in policies:
        make_policy(spec)  # an unknown name or a bad checkpoint fails here
    specs = trail_runs(policies, trail, repeats, profile, steering, controller_config)
    runs = run_specs(
        run_one,
        specs,
        TrailResult,
        args=(max_failures, max_episode_s),
        workers=workers,
        run_dir=Path(out) / "runs" if out is not None else None,
        ray_address=ray_address,
        progress=progress,
    )
    report = TrailReport(
        trail=trail,
        profile=profile,
        steering=steering,
        repeats=repeats,
        workers=workers,
        wall_s=round(runs.wall_s, 1),
        summary=summarize(runs.results),
        runs=runs.results,
    )
    if out is not None:
        write_trail_report(report, Path(out))
    return report


def summarize(results: Sequence[TrailResult]) -> tuple[TrailSummary, ...]:
    """One row per policy (in the order of first appearance): its runs' means and totals."""
    rows = []
    for policy in dict.fromkeys(r.policy for r in results):
        rs = [r for r in results if r.policy == policy]
        t = np.array([r.traversal_time_s for r in rs]) / 60.0
        fails = np.array([r.failures for r in rs])
        terr = {}
        for r in rs:
            for k, v in r.speed_by_terrain_mps.items():
                terr.setdefault(k, []).append(v)
        paper = PAPER_TRAIL.get(_paper_key(policy))
        metres = float(sum(r.reached_m - r.path.x_m[0] for r in rs))  # walked, start to end
        rate = poisson_rate(int(fails.sum()), metres) if metres > 0 else None
        per_km = 1000.0 / PER_M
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
                failures_per_km=None if rate is None else round(rate.rate * per_km, 3),
                failures_per_km_low=None if rate is None else round(rate.low * per_km, 3),
                failures_per_km_high=None if rate is None else round(rate.high * per_km, 3),
            )
        )
    return tuple(rows)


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
        if r.completed < r.runs:  # gave up after max_failures
            time_txt = f"∞ ({r.runs - r.completed}/{r.runs} stopped, at ≥ {r.reached_m_min:.0f} m)"
        per_km = []  # reports stored before the rates lack their column
        if rated:
            low, high = r.failures_per_km_low, r.failures_per_km_high
            per_km = ["—" if low is None else f"{r.failures_per_km:.2f} ({low:.2f} to {high:.2f})"]
        rows.append(
            [
                display_name(r.policy),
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
        f"Trail benchmark: {report.trail}{profile_note(report.profile)}{steering_note(report.steering)}, "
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
    )


def progress_line(res: TrailResult) -> None:
    """One line on stderr for a finished run."""
    print(
        f"  {res.policy} seed {res.seed}: {res.traversal_time_s / 60:.2f} min, "
        f"{res.failures} failure{'' if res.failures == 1 else 's'} ({res.wall_s} s)",
        file=sys.stderr,
        flush=True,
    )
