"""``semloco bench sweep``: which speeds each terrain class tolerates (the safety sweep).

For every class, its course (``envs/trails/courses/course_<class>.toml``: a lead-in, 15 m of
the class, a run-out) is walked at each fixed speed with the selector's gait, several
trials each with a different terrain instance (bumps, textures: trial ``k`` walks terrain seed
``CALIBRATION.seed(k)`` of `semloco.terrain.seeds`, the range for tuning the terrain, stored
as the trial's ``terrain_seed``) and ``env.reset`` seed (sensor noise). A
trial succeeds when the robot reaches the end of the class stretch without a failure.
A class's ``max_safe_speed_mps`` is the highest speed whose trials *and all slower
speeds' trials* all succeed (on long courses: by their fall rates, `run_sweep`; the cells are
counted in `semloco.bench.sweep_cells`, whose names this module also gives); ``--write``
stores it in the catalogue. As in the trail benchmarks and the paper, where a person steered while
the speed was fixed, the operator steers every trial back to the course's centre line from the
robot's true pose (`semloco.bench.steering.operator_steers`); ``steering="none"`` walks it
with no yaw command at all, as sweeps stored before steering was chosen did.

Trials run through `semloco.bench.runner.run_all`: in local processes or on Ray with the
same numbers as a serial run, and, with a ``run_dir``, resumable: a stored trial is reused for
the same class physics, speed, gait, robot profile and controller settings (`SweepRun`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from semloco.bench.report import profile_suffix
from semloco.bench.results import LearnedSpeedCell, SweepReport, SweepTrial, TrailResult
from semloco.bench.runner import controller_for_runs, run_specs
from semloco.bench.steering import SWEEP_STEERING, operator_steers
from semloco.bench.sweep_cells import (  # noqa: F401  (the sweep's public names)
    PAPER_TRIAL_M,
    REACHED_TOL_M,
    SAFE_P_ALL_OF_FIVE,
    TOO_SLOW,
    fall_rate,
    max_safe_speed,
    max_safe_speed_from_rates,
    reached_end,
    recount,
    sweep_cell,
)
from semloco.control import GaitSelector
from semloco.robot.profiles import DEFAULT_PROFILE, robot_profile
from semloco.sim.failures import Failure
from semloco.terrain.seeds import CALIBRATION

if TYPE_CHECKING:
    from semloco.control import ControllerConfig

DEFAULT_SPEEDS = (0.5, 0.75, 1.0, 1.25, 1.5)

LEAD_M = 2.0
"""A long course's asphalt lead-in and run-out around the class's stretch."""


@dataclass(frozen=True)
class SweepRun:
    """One trial: a class's course at one speed with one seed; its fields are its stored key
    (the controller settings by their digest, `semloco.bench.runner.spec_fields`)."""

    terrain: str
    speed_mps: float
    trial: int
    swing_height_m: float | None = None  # override the selector's SH (other gait values kept)
    physics: str = ""  # digest of the class's entry: a stored trial of other physics is re-run
    terrain_seed: int | None = None  # None: the calibration range's seed of ``trial``
    profile: str = DEFAULT_PROFILE  # the simulated robot (`semloco.robot.profiles`)
    controller: ControllerConfig | None = None  # None: the env's default (`controller_for_runs`)
    distance_m: float | None = None  # a long-course trial: this much of the class, put back after failures
    steering: str = "operator"  # who steers (`semloco.bench.steering.SWEEP_STEERING`)

    def __post_init__(self):
        if self.steering not in SWEEP_STEERING:
            raise ValueError(f"steering must be one of {SWEEP_STEERING}, got {self.steering!r}")
        if self.terrain_seed is None:
            object.__setattr__(self, "terrain_seed", CALIBRATION.seed(self.trial))
        object.__setattr__(self, "controller", controller_for_runs(self.controller))
        if self.distance_m is not None and not (np.isfinite(self.distance_m) and self.distance_m >= 1.0):
            raise ValueError(f"distance_m must be at least 1 m, got {self.distance_m}")

    @property
    def slug(self) -> str:
        sh = "" if self.swing_height_m is None else f"-sh{self.swing_height_m:g}"
        far = "" if self.distance_m is None else f"-{self.distance_m:g}m"
        return (
            f"{self.terrain}-{self.speed_mps:g}mps{sh}{far}{profile_suffix(self.profile)}-trial{self.trial}"
        )


def _action(run: SweepRun) -> np.ndarray:
    """The trial's fixed command: the speed with the selector's gait (its SH replaced if set)."""
    if run.swing_height_m is None:
        return np.array([run.speed_mps, 0.0], np.float32)
    g = GaitSelector().gait(run.speed_mps)
    return np.array(
        [run.speed_mps, 0.0, g.stepping_frequency_hz, run.swing_height_m, g.base_height_m], np.float32
    )


def _steered(run: SweepRun, action: np.ndarray, env) -> np.ndarray:
    """The trial's command this step: the operator's yaw rate from ``env``'s true pose, or none."""
    return operator_steers(action, env.robot.privileged_state()) if run.steering == "operator" else action


def run_trial(run: SweepRun, catalogue_path: str | None = None) -> SweepTrial:
    """Walk one course at a fixed speed; returns success, failure kind and time (a long-course
    trial, ``run.distance_m``: `run_distance_trial`)."""
    from semloco.envs import make_terrain_env
    from semloco.terrain import load_trail

    if run.distance_m is not None:
        return run_distance_trial(run, catalogue_path)

    trail = load_trail(run.terrain)
    # the class stretch is the second segment of every course
    goal = trail.segment_start(2)
    skill_mode = run.swing_height_m is not None
    env = make_terrain_env(
        trail=trail,
        terrain_seed=run.terrain_seed,
        camera=False,
        catalogue_path=catalogue_path,
        max_episode_s=goal / run.speed_mps * 2.0 + 10.0,
        action_mode="skill" if skill_mode else "speed",
        profile=run.profile,
        controller_config=run.controller,
    )
    try:
        env.reset(seed=run.trial)
        action = _action(run)
        failure, info = None, {}
        while True:
            _, _, terminated, truncated, info = env.step(_steered(run, action, env))
            if terminated:
                failure = info["failure"]
                break
            if info["x_m"] >= goal or truncated:
                break
        success = failure is None and info["x_m"] >= goal
        # not reaching the end in twice the nominal time counts as trapped
        failed = Failure.from_json(failure) if failure is not None else None
        kind = failed.kind if failed is not None else (None if success else TOO_SLOW)
        return SweepTrial(
            terrain=run.terrain,
            speed_mps=run.speed_mps,
            trial=run.trial,
            terrain_seed=run.terrain_seed,
            profile=run.profile,
            success=success,
            failure=kind,
            cause=None if failed is None else failed.cause,
            x_m=info["x_m"],
            time_s=info["time_s"],
        )
    finally:
        env.close()


def long_course(terrain: str, distance_m: float):
    """A long course: `LEAD_M` of asphalt, ``distance_m`` of ``terrain``, `LEAD_M` of asphalt."""
    from semloco.terrain.trail import Segment, TrailSpec

    segments = (Segment("asphalt", LEAD_M), Segment(terrain, float(distance_m)), Segment("asphalt", LEAD_M))
    return TrailSpec(f"long_{terrain}_{distance_m:g}m", segments)


def run_distance_trial(run: SweepRun, catalogue_path: str | None = None) -> SweepTrial:
    """Walk ``run.distance_m`` of the class at a fixed speed, the robot put back on its feet
    where it failed after every failure (`RecoverFromFailures`), to the end of the class's
    stretch or twice the nominal time; every failure is counted."""
    from semloco.envs import make_terrain_env
    from semloco.envs.wrappers import RecoverFromFailures

    trail = long_course(run.terrain, run.distance_m)
    start, goal = LEAD_M, LEAD_M + run.distance_m
    base = make_terrain_env(
        trail=trail, terrain_seed=run.terrain_seed, camera=False, catalogue_path=catalogue_path,
        max_episode_s=goal / run.speed_mps * 2.0 + 10.0,
        action_mode="speed" if run.swing_height_m is None else "skill",
        profile=run.profile, controller_config=run.controller,
    )  # fmt: skip
    env = RecoverFromFailures(base, max_failures=10_000)
    try:
        _, info = env.reset(seed=run.trial)
        action = _action(run)
        while True:
            _, _, terminated, truncated, info = env.step(_steered(run, action, base))
            if terminated or truncated or info["x_m"] >= goal:
                break
    finally:
        env.close()
    log = [Failure.from_json(f) for f in info["failure_log"]]
    kinds = tuple(f"{f.kind}:{f.cause}" if f.kind == "fall" and f.cause else f.kind for f in log)
    first = log[0] if log else None
    walked = min(max(info["x_m"], start), goal) - start
    return SweepTrial(
        terrain=run.terrain, speed_mps=run.speed_mps, trial=run.trial, terrain_seed=run.terrain_seed,
        profile=run.profile, success=not log, failure=None if first is None else first.kind,
        cause=None if first is None else first.cause, x_m=info["x_m"], time_s=info["time_s"],
        distance_m=round(float(walked), 3), failure_kinds=kinds,
    )  # fmt: skip


def _check_sweep(catalogue, terrains, speeds, trials, workers, distance_m, profile) -> None:
    """Refuse a sweep's bad arguments before any walking."""
    unknown = sorted(set(terrains) - set(catalogue))
    if unknown:
        raise ValueError(f"unknown terrain(s) {unknown}; known: {', '.join(sorted(catalogue))}")
    if trials < 1 or not speeds:
        raise ValueError("need at least one trial and one speed")
    if workers < 1:
        raise ValueError(f"workers must be ≥ 1, got {workers}")
    if distance_m is not None and not (np.isfinite(distance_m) and distance_m >= trials):
        raise ValueError(f"distance_m must be at least 1 m per trial, got {distance_m} for {trials} trials")
    robot_profile(profile)


def _physics_digests(catalogue, terrains) -> dict[str, str]:
    """Each class's physics for the trials' keys: its entry less ``max_safe_speed_mps`` (what the
    sweep measures: ``--write`` would void every run) and the feet's contact on its course."""
    from semloco.terrain.catalogue import catalogue_digest
    from semloco.terrain.foot_ground import DEFAULT_FOOT_CONTACT, contact_tag

    feet = contact_tag(DEFAULT_FOOT_CONTACT)
    return {t: catalogue_digest([catalogue[t]], exclude=("max_safe_speed_mps",)) + feet for t in terrains}


def run_sweep(
    terrains: list[str] | None = None,
    speeds=DEFAULT_SPEEDS,
    trials: int = 5,
    workers: int = 1,
    catalogue_path: str | None = None,
    progress=None,
    swing_height_m: float | None = None,
    run_dir: Path | str | None = None,
    ray_address: str | None = None,
    profile: str = DEFAULT_PROFILE,
    controller_config: ControllerConfig | None = None,
    distance_m: float | None = None,
    inline: bool | None = None,
    steering: str = "operator",
) -> SweepReport:
    """Run the sweep; returns per-class success rates and ``max_safe_speed_mps``.

    ``distance_m`` makes every cell a long course: its ``trials`` trials (each a fresh terrain
    instance) walk ``distance_m / trials`` of the class each, put back after every failure, and
    the cell reports its failures per 100 m with an exact 95 % Poisson interval and the chance
    that five trials of `PAPER_TRIAL_M` all succeed (`FallRate`); the safe speed is then the
    highest whose chance, and every slower one's, is at least `SAFE_P_ALL_OF_FIVE`.

    ``profile`` is the simulated robot (`semloco.robot.profiles`) and ``controller_config`` the
    controller's settings (None: the env's defaults); both are part of every trial's key, as
    is ``steering``, who steers (`semloco.bench.steering.SWEEP_STEERING`).

    ``swing_height_m`` replaces the selector's swing height in every run (to isolate SH).
    With ``run_dir`` every trial's result is stored there and reused (resume);
    ``ray_address`` runs the trials on Ray (see `semloco.bench.runner.run_all`); ``inline`` runs
    them in this process (None: with one worker, as `semloco.bench.trail.run_trail_bench`).
    """
    from semloco.terrain import load_catalogue

    catalogue = load_catalogue(catalogue_path)
    terrains = list(terrains or catalogue)
    _check_sweep(catalogue, terrains, speeds, trials, workers, distance_m, profile)
    digest = _physics_digests(catalogue, terrains)
    controller = controller_for_runs(controller_config)
    per_trial = None if distance_m is None else round(float(distance_m) / trials, 6)
    specs = [
        SweepRun(
            t,
            float(s),
            k,
            swing_height_m,
            digest[t],
            profile=profile,
            controller=controller,
            distance_m=per_trial,
            steering=steering,
        )
        for t in terrains
        for s in speeds
        for k in range(trials)
    ]
    runs = run_specs(
        run_trial, specs, SweepTrial, args=(catalogue_path,), workers=workers, run_dir=run_dir,
        ray_address=ray_address, progress=progress, inline=workers == 1 if inline is None else inline,
    )  # fmt: skip
    cells = {
        t: sweep_cell(runs.results, t, speeds, catalogue[t].max_safe_speed_mps, per_trial) for t in terrains
    }
    return SweepReport(
        profile=profile, speeds_mps=tuple(speeds), trials=trials, swing_height_m=swing_height_m,
        distance_m=distance_m, steering=steering, terrains=cells, runs=runs.results, wall_s=runs.wall_s,
    )  # fmt: skip


def set_catalogue_value(text: str, terrain: str, key: str, value: float) -> str:
    """``text`` of a catalogue TOML with ``key = value`` set in ``[terrain.<terrain>]`` (the
    rest of the file, comments included, unchanged)."""
    header = re.search(rf"^\[terrain\.{re.escape(terrain)}\]\s*$", text, re.M)
    if header is None:
        raise ValueError(f"catalogue has no [terrain.{terrain}] table")
    following = re.search(r"^\[", text[header.end() :], re.M)
    end = header.end() + (following.start() if following else len(text) - header.end())
    section, n = re.subn(
        rf"^({re.escape(key)}\s*=\s*)\S+",
        lambda m: f"{m.group(1)}{value}",
        text[header.end() : end],
        count=1,
        flags=re.M,
    )
    if n != 1:
        raise ValueError(f"[terrain.{terrain}] has no {key} line")
    return text[: header.end()] + section + text[end:]


def write_max_safe_speeds(report: SweepReport, catalogue_path: Path) -> None:
    """Store the measured ``max_safe_speed_mps`` of each class in the catalogue TOML (in place)."""
    text = catalogue_path.read_text()
    for name, cell in report.terrains.items():
        text = set_catalogue_value(text, name, "max_safe_speed_mps", cell.max_safe_speed_mps)
    catalogue_path.write_text(text)


def learned_speeds(
    policy_ckpt: str,
    terrains: list[str],
    trials: int,
    workers: int = 1,
    run_dir: Path | str | None = None,
    ray_address: str | None = None,
    progress=None,
    profile: str = DEFAULT_PROFILE,
    controller_config: ControllerConfig | None = None,
) -> dict[str, LearnedSpeedCell]:
    """Mean walking speed of a learned policy over each class's stretch of its course (runs of
    `semloco.bench.trail.run_one`, stored by the same key)."""
    from semloco.bench.trail import run_one, trail_runs

    policy = f"learned:{policy_ckpt}"
    specs = [
        run
        for t in terrains
        for run in trail_runs([policy], t, trials, profile, controller_config=controller_config)
    ]
    runs = run_specs(
        run_one,
        specs,
        TrailResult,
        workers=workers,
        run_dir=run_dir,
        ray_address=ray_address,
        progress=progress,
    )
    out = {}
    for t in terrains:
        rs = [r for r in runs.results if r.trail == t]
        out[t] = LearnedSpeedCell(
            mean_speed_mps=round(float(np.mean([r.speed_by_terrain_mps.get(t, np.nan) for r in rs])), 4),
            failures=int(sum(r.failures for r in rs)),
        )
    return out
