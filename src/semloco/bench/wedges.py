"""``semloco bench wedges``: how often the height field traps a foot, and how often the robot falls.

A MuJoCo height field is a union of triangular prisms. A small foot sphere that sinks about its
radius into a steep cell meets the prisms' vertical side walls: contacts with horizontal normals
on opposite sides squeeze it with hundreds of newtons and hold it while the leg is meant to
swing, the robot trips, and it often falls a second later. Nothing of the sort happens on real
ground, so a terrain class (its bumps, its contact) must keep it rare. This benchmark is the
check: it walks a trail at fixed speeds and counts *wedges* — a foot's contact sensor held above
``force_n`` for ``hold_s`` (a trotting A1 loads a stance foot with ≈ 60 N and touch-down peaks
pass in a few milliseconds) — and failures, per 100 m. A run's ``seed`` ``k`` walks terrain
seed ``CALIBRATION.seed(k)`` (`semloco.terrain.seeds`: wedges are what the terrain is tuned
against), stored as its ``terrain_seed``, and seeds ``env.reset`` (sensor noise).

Runs are independent (`semloco.bench.runner.run_all`): ``workers`` processes, resumable from
``out/runs/`` (a stored run is reused for the same `WedgeRun`, controller settings included).
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from semloco.bench.report import markdown_table, profile_note, profile_suffix, write_report
from semloco.bench.results import WedgeReport, WedgeResult, WedgeSummary
from semloco.bench.runner import controller_for_runs, run_specs, spec_fields
from semloco.robot import a1
from semloco.robot.profiles import DEFAULT_PROFILE, robot_profile
from semloco.sim.failures import Failure
from semloco.terrain.seeds import CALIBRATION

GROUND_WORDS = {
    "hfield": "height field",
    "surface": "continuous surface",
    "sampled": "height field's surface (plates, no prism walls)",
}
"""How a report names what the feet stood on (`semloco.terrain.foot_ground.FOOT_CONTACT_MODES`)."""

if TYPE_CHECKING:
    from semloco.control import ControllerConfig

WEDGE_FORCE_N = 400.0
"""Contact-sensor reading that no walking load reaches for long (about 6 times a stance foot's)."""
WEDGE_HOLD_S = 0.05
"""How long a foot must stay above `WEDGE_FORCE_N` to count as wedged."""


@dataclass(frozen=True)
class WedgeRun:
    trail: str
    speed_mps: float
    seed: int
    physics: str = ""  # digest of the trail's terrain classes: a stored run of other physics is re-run
    terrain_seed: int | None = None  # None: the calibration range's seed of ``seed``
    profile: str = DEFAULT_PROFILE  # the simulated robot (`semloco.robot.profiles`)
    foot_contact: str = "hfield"  # what the feet stand on (`semloco.terrain.world.WorldConfig`)
    catalogue: str | None = None  # terrain catalogue TOML (None: the shipped one; `physics` keys it)
    controller: ControllerConfig | None = None  # None: the env's default (`controller_for_runs`)

    def __post_init__(self):
        if self.terrain_seed is None:
            object.__setattr__(self, "terrain_seed", CALIBRATION.seed(self.seed))
        object.__setattr__(self, "controller", controller_for_runs(self.controller))

    @property
    def slug(self) -> str:
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(self.trail).stem)[-60:]
        contact = "" if self.foot_contact == "hfield" else f"-{self.foot_contact}"
        return f"{name}-{self.speed_mps:g}mps{profile_suffix(self.profile)}{contact}-seed{self.seed}"


class WedgeDetector:
    """A ``before_substep`` callback counting feet held above ``force_n`` for ``hold_s``.

    Parameters
    ----------
    model : the compiled model (for the A1's foot contact sensors).
    sim_dt_s : the physics substep.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        sim_dt_s: float,
        force_n: float = WEDGE_FORCE_N,
        hold_s: float = WEDGE_HOLD_S,
    ):
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, n) for n in a1.FOOT_FORCE_SENSORS]
        self._adr = model.sensor_adr[ids]
        self.force_n = float(force_n)
        self.hold_steps = max(1, round(hold_s / sim_dt_s))
        self._held = np.zeros(a1.NUM_LEGS, int)
        self.wedges = 0
        self.peak_force_n = 0.0

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        force = data.sensordata[self._adr]
        self._held = np.where(force > self.force_n, self._held + 1, 0)
        self.wedges += int(np.count_nonzero(self._held == self.hold_steps))
        self.peak_force_n = max(self.peak_force_n, float(force.max()))


def run_one(run: WedgeRun, force_n: float = WEDGE_FORCE_N, hold_s: float = WEDGE_HOLD_S) -> WedgeResult:
    """Walk ``run.trail`` at ``run.speed_mps`` (gait from the selector), failures recovered."""
    from semloco.envs import make_terrain_env
    from semloco.envs.wrappers import RecoverFromFailures
    from semloco.policies import FixedSpeed
    from semloco.terrain.world import WorldConfig

    policy = FixedSpeed(f"fixed:{run.speed_mps:g}", run.speed_mps)
    base = make_terrain_env(
        trail=run.trail,
        action_mode="skill",
        terrain_seed=run.terrain_seed,
        camera=policy.needs_image,
        profile=run.profile,
        world_config=WorldConfig(foot_contact=run.foot_contact),
        catalogue_path=run.catalogue,
        controller_config=run.controller,
    )
    env = RecoverFromFailures(base, max_failures=50)
    detector = WedgeDetector(base.robot.model, base.robot.config.sim_dt_s, force_n, hold_s)
    t0 = time.perf_counter()
    try:
        obs, info = env.reset(seed=run.seed)
        base.robot.before_substep.append(detector)
        x0 = info["x_m"]
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs, info))
            done = terminated or truncated
    finally:
        env.close()
    distance = float(info["x_m"] - x0)
    return WedgeResult(
        **spec_fields(run),
        distance_m=round(distance, 3),
        wedges=detector.wedges,
        failures=info["failures"],
        failure_log=tuple(Failure.from_json(f) for f in info["failure_log"]),
        peak_foot_force_n=round(detector.peak_force_n, 1),
        wall_s=round(time.perf_counter() - t0, 1),
    )


def run_wedge_bench(
    trail: str,
    speeds: list[float],
    seeds: int = 3,
    workers: int = 1,
    out: Path | str | None = None,
    progress=None,
    force_n: float = WEDGE_FORCE_N,
    hold_s: float = WEDGE_HOLD_S,
    profile: str = DEFAULT_PROFILE,
    foot_contact: str = "hfield",
    catalogue_path: str | None = None,
    controller_config: ControllerConfig | None = None,
) -> WedgeReport:
    """Every speed × ``seeds`` terrain instances on ``trail``; the report (runs + summary).

    ``profile`` is the simulated robot (`semloco.robot.profiles`), ``foot_contact`` what the
    feet stand on (`semloco.terrain.world.WorldConfig`), ``controller_config`` the controller's
    settings (None: the env's defaults); all three are part of every run's key, and so is the
    digest of the trail's classes in ``catalogue_path`` (None: the shipped catalogue).
    """
    from semloco.bench.trail import physics_digest
    from semloco.terrain.world import WorldConfig

    if seeds < 1 or workers < 1:
        raise ValueError(f"seeds and workers must be ≥ 1, got {seeds}, {workers}")
    for v in speeds:
        if not 0.0 < v <= 2.0:
            raise ValueError(f"speed {v} m/s outside (0, 2]")
    # an unreadable catalogue, an unknown trail or class, profile or foot contact fails before any walking
    physics = physics_digest(trail, catalogue_path)
    robot_profile(profile)
    WorldConfig(foot_contact=foot_contact)
    catalogue = None if catalogue_path is None else str(catalogue_path)
    controller = controller_for_runs(controller_config)
    specs = [
        WedgeRun(
            trail,
            float(v),
            s,
            physics,
            profile=profile,
            foot_contact=foot_contact,
            catalogue=catalogue,
            controller=controller,
        )
        for v in speeds
        for s in range(seeds)
    ]
    runs = run_specs(
        run_one,
        specs,
        WedgeResult,
        args=(force_n, hold_s),
        workers=workers,
        run_dir=Path(out) / "runs" if out is not None else None,
        progress=progress,
    )
    report = WedgeReport(
        trail=trail,
        profile=profile,
        foot_contact=foot_contact,
        catalogue=catalogue,
        seeds=seeds,
        force_n=force_n,
        hold_s=hold_s,
        wall_s=round(runs.wall_s, 1),
        summary=tuple(_summary(runs.results, float(v)) for v in speeds),
        runs=runs.results,
    )
    if out is not None:
        write_report(out, "wedges", report.to_json(), markdown=format_wedges(report) + "\n")
    return report


def _summary(results: Sequence[WedgeResult], speed_mps: float) -> WedgeSummary:
    rows = [r for r in results if r.speed_mps == speed_mps]
    metres = sum(r.distance_m for r in rows)
    wedges, failures = sum(r.wedges for r in rows), sum(r.failures for r in rows)
    falls = sum(1 for r in rows for f in r.failure_log if f.kind == "fall")
    return WedgeSummary(
        speed_mps=speed_mps,
        distance_m=round(metres, 1),
        wedges=wedges,
        wedges_per_100m=round(100.0 * wedges / max(metres, 1e-9), 2),
        failures=failures,
        failures_per_100m=round(100.0 * failures / max(metres, 1e-9), 2),
        falls=falls,
        falls_per_100m=round(100.0 * falls / max(metres, 1e-9), 2),
    )


def format_wedges(report: WedgeReport) -> str:
    """The report's Markdown: one row per speed."""
    per = "per 100 m"
    header = ["speed (m/s)", "distance (m)", "wedges", per, "failures", per, "falls", per]
    rows = [
        [
            f"{row.speed_mps:g}",
            f"{row.distance_m:.0f}",
            row.wedges,
            f"{row.wedges_per_100m:.2f}",
            row.failures,
            f"{row.failures_per_100m:.2f}",
            row.falls,
            f"{row.falls_per_100m:.2f}",
        ]
        for row in report.summary
    ]
    ground = GROUND_WORDS.get(report.foot_contact, report.foot_contact)
    return (
        f"Wedged feet on {report.trail}{profile_note(report.profile)}, feet on the {ground} "
        f"({report.seeds} terrain "
        "seeds per speed; a wedge is a foot "
        f"sensor above {report.force_n:g} N for {1000 * report.hold_s:.0f} ms):\n\n"
        + markdown_table(header, rows)
    )
