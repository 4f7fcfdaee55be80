"""``semloco bench wedges``: how often the height field traps a foot, and how often the robot falls.

A MuJoCo height field is a union of triangular prisms. A small foot sphere that sinks about its
radius into a steep cell meets the prisms' vertical side walls: contacts with horizontal normals
on opposite sides squeeze it with hundreds of newtons and hold it while the leg is meant to
swing, the robot trips, and it often falls a second later. Nothing of the sort happens on real
ground, so a terrain class (its bumps, its contact) must keep it rare. This benchmark is the
check: it walks a trail at fixed speeds and counts *wedges* — a foot's contact sensor held above
``force_n`` for ``hold_s`` (a trotting A1 loads a stance foot with ≈ 60 N and touch-down peaks
pass in a few milliseconds) — and failures, per 100 m.

Runs are independent (`semloco.bench.runner.run_all`): ``workers`` processes, resumable from
``out/runs/``.
"""

from __future__ import annotations

import re
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np

from semloco.bench.runner import run_all
from semloco.robot import a1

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

    @property
    def slug(self) -> str:
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(self.trail).stem)[-60:]
        return f"{name}-{self.speed_mps:g}mps-seed{self.seed}"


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


def run_one(run: WedgeRun, force_n: float = WEDGE_FORCE_N, hold_s: float = WEDGE_HOLD_S) -> dict:
    """Walk ``run.trail`` at ``run.speed_mps`` (gait from the selector), failures recovered."""
    from semloco.envs import A1TerrainEnv
    from semloco.envs.wrappers import RecoverFromFailures
    from semloco.policies import FixedSpeed

    base = A1TerrainEnv(trail=run.trail, action_mode="skill", terrain_seed=run.seed, camera=False)
    env = RecoverFromFailures(base, max_failures=50)
    policy = FixedSpeed(f"fixed:{run.speed_mps:g}", run.speed_mps)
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
    return {
        **asdict(run),
        "distance_m": round(distance, 3),
        "wedges": detector.wedges,
        "failures": info["failures"],
        "failure_log": [{k: f[k] for k in ("kind", "reason", "x_m")} for f in info["failure_log"]],
        "peak_foot_force_n": round(detector.peak_force_n, 1),
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def run_wedge_bench(
    trail: str,
    speeds: list[float],
    seeds: int = 3,
    workers: int = 1,
    out: Path | str | None = None,
    progress=None,
    force_n: float = WEDGE_FORCE_N,
    hold_s: float = WEDGE_HOLD_S,
) -> dict:
    """Every speed × ``seeds`` terrain instances on ``trail``; the report (runs + summary)."""
    from semloco.bench.trail import physics_digest
    from semloco.terrain import load_trail

    if seeds < 1 or workers < 1:
        raise ValueError(f"seeds and workers must be ≥ 1, got {seeds}, {workers}")
    for v in speeds:
        if not 0.0 < v <= 2.0:
            raise ValueError(f"speed {v} m/s outside (0, 2]")
    load_trail(trail)  # an unknown trail fails before any walking
    physics = physics_digest(trail)
    runs = [WedgeRun(trail, float(v), s, physics) for v in speeds for s in range(seeds)]
    t0 = time.perf_counter()
    results = run_all(
        run_one,
        runs,
        args=(force_n, hold_s),
        workers=workers,
        run_dir=Path(out) / "runs" if out is not None else None,
        progress=progress,
    )
    summary = []
    for v in speeds:
        rows = [r for r in results if r["speed_mps"] == float(v)]
        metres = sum(r["distance_m"] for r in rows)
        wedges, failures = sum(r["wedges"] for r in rows), sum(r["failures"] for r in rows)
        summary.append(
            {
                "speed_mps": float(v),
                "distance_m": round(metres, 1),
                "wedges": wedges,
                "wedges_per_100m": round(100.0 * wedges / max(metres, 1e-9), 2),
                "failures": failures,
                "failures_per_100m": round(100.0 * failures / max(metres, 1e-9), 2),
            }
        )
    report = {
        "trail": trail,
        "seeds": seeds,
        "force_n": force_n,
        "hold_s": hold_s,
        "wall_s": round(time.perf_counter() - t0, 1),
        "summary": summary,
        "runs": results,
    }
    if out is not None:
        import json

        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "wedges.json").write_text(json.dumps(report, indent=2))
        (Path(out) / "wedges.md").write_text(format_wedges(report) + "\n")
    return report


def format_wedges(report: dict) -> str:
    lines = [
        f"Wedged feet on {report['trail']} ({report['seeds']} terrain seeds per speed; a wedge is a foot "
        f"sensor above {report['force_n']:g} N for {1000 * report['hold_s']:.0f} ms):",
        "",
        "| speed (m/s) | distance (m) | wedges | per 100 m | failures | per 100 m |",
        "|---|---|---|---|---|---|",
    ]
    for row in report["summary"]:
        lines.append(
            f"| {row['speed_mps']:g} | {row['distance_m']:.0f} | {row['wedges']} "
            f"| {row['wedges_per_100m']:.2f} | {row['failures']} | {row['failures_per_100m']:.2f} |"
        )
    return "\n".join(lines)
