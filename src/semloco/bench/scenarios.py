"""``semloco bench scenarios``: the walking controller's acceptance scenarios.

Each scenario is a `WalkConfig` plus the pass criteria it is judged by; the table is data,
so adding a scenario is one entry. Figures come from simulator ground truth while the
controller uses only its own estimates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from semloco.sim.scene import WalkSceneSpec
from semloco.sim.walk import WalkConfig, WalkResult, run_walk


@dataclass(frozen=True)
class Scenario:
    """A named walk and what counts as passing it.

    Attributes
    ----------
    speed_tolerance : allowed relative error of the mean forward speed (None: not judged).
    yaw_tolerance : allowed relative error of the mean yaw rate (None: not judged).
    max_drift_m : allowed lateral drift (None: not judged).
    """

    name: str
    walk: WalkConfig
    speed_tolerance: float | None = None
    yaw_tolerance: float | None = None
    max_drift_m: float | None = None

    def judge(self, r: WalkResult) -> list[str]:
        """Reasons this run fails the scenario (empty when it passes)."""
        why = []
        if r.falls:
            why.append(f"fell at {r.fall_time_s} s")
        if self.speed_tolerance is not None:
            err = abs(r.mean_speed_mps - self.walk.speed_mps) / self.walk.speed_mps
            if not err <= self.speed_tolerance:
                why.append(f"speed {r.mean_speed_mps:.3f} m/s is {100 * err:.1f}% off {self.walk.speed_mps}")
        if self.yaw_tolerance is not None:
            err = abs(r.mean_yaw_rate - self.walk.yaw_rate_radps) / abs(self.walk.yaw_rate_radps)
            if not err <= self.yaw_tolerance:
                why.append(f"yaw rate {r.mean_yaw_rate:.3f} rad/s is {100 * err:.1f}% off")
        if self.max_drift_m is not None and not (r.lateral_drift_m or 0.0) < self.max_drift_m:
            why.append(f"drifted {r.lateral_drift_m:.3f} m sideways")
        return why


def default_scenarios(duration_s: float = 20.0) -> list[Scenario]:
    """The scenarios of the controller's acceptance list (flat speeds, turning, disturbances)."""
    flat = [
        Scenario(f"flat_{v:g}mps", WalkConfig(speed_mps=v, duration_s=duration_s), 0.10, None, 0.5)
        for v in (0.5, 0.8, 1.0, 1.25, 1.5)
    ]
    return [
        *flat,
        Scenario(
            "yaw_0.5radps",
            WalkConfig(speed_mps=0.5, yaw_rate_radps=0.5, duration_s=duration_s),
            yaw_tolerance=0.20,
        ),
        Scenario("push_30N_1mps", WalkConfig(speed_mps=1.0, push_n=30.0, push_at_s=5.0, duration_s=10.0)),
        Scenario(
            "payload_2kg_1mps",
            WalkConfig(speed_mps=1.0, duration_s=10.0, scene=WalkSceneSpec(payload_kg=2.0)),
        ),
        Scenario(
            "ramp_10deg_0.5mps",
            WalkConfig(speed_mps=0.5, duration_s=max(duration_s, 20.0), scene=WalkSceneSpec(slope_deg=10.0)),
        ),
    ]


def run_scenarios(
    scenarios: list[Scenario] | None = None, seed: int = 0, only: list[str] | None = None, progress=None
) -> dict:
    """Run scenarios (all, or those named in ``only``); returns a JSON-ready report."""
    scenarios = scenarios or default_scenarios()
    if only:
        known = {s.name for s in scenarios}
        unknown = sorted(set(only) - known)
        if unknown:
            raise ValueError(f"unknown scenario(s) {unknown}; known: {sorted(known)}")
        scenarios = [s for s in scenarios if s.name in only]
    rows = []
    for s in scenarios:
        result = run_walk(replace(s.walk, seed=seed))
        failures = s.judge(result)
        rows.append(
            {"name": s.name, "passed": not failures, "failures": failures, **_clean(result.to_dict())}
        )
        if progress is not None:
            progress(rows[-1])
    return {"seed": seed, "passed": all(r["passed"] for r in rows), "scenarios": rows}


def _clean(d: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


def format_scenarios(report: dict) -> str:
    lines = [
        "| scenario | pass | speed (m/s) | yaw (rad/s) | drift (m) | falls | notes |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in report["scenarios"]:
        drift = "-" if r["lateral_drift_m"] is None else f"{r['lateral_drift_m']:.3f}"
        lines.append(
            f"| {r['name']} | {'yes' if r['passed'] else 'NO'} | {r['mean_speed_mps']:.3f} | "
            f"{r['mean_yaw_rate']:.3f} | {drift} | {r['falls']} | {'; '.join(r['failures'])} |"
        )
    return "\n".join(lines)
