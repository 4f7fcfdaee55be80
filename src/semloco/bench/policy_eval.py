"""A speed policy walking a trail in the env, compared with the demonstrator (closed loop)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from semloco.bench.results import ClosedLoopResult, SegmentSpeed
from semloco.control.gait import SPEED_CLIP_MPS
from semloco.demos.dataset import DemoDataset
from semloco.perception.policy import SpeedPolicy
from semloco.robot.profiles import DEFAULT_PROFILE
from semloco.sim.failures import Failure
from semloco.terrain.seeds import EVALUATION
from semloco.training.evaluation import r_squared


def closed_loop_r2(
    policy: SpeedPolicy,
    demos: Path | str,
    trail: str | None = None,
    seed: int = 0,
    progress: bool = False,
    profile: str = DEFAULT_PROFILE,
    looks: str = "plain",
) -> ClosedLoopResult:
    """Walk ``trail`` (default: the demonstrations' trail) with the policy choosing the speed
    from the camera, and compare its per-segment mean command with the demonstrator's
    per-segment mean over the demonstration folder (R² over segments). Failures are counted
    and the robot put back on its feet, as in the paper. The walk's terrain is
    ``EVALUATION.seed(seed)`` (`semloco.terrain.seeds`: never a demonstration's); the robot
    is ``profile`` (`semloco.robot.profiles`), the camera's range of looks ``looks``
    (`semloco.envs.looks`)."""
    from tqdm import tqdm

    from semloco.envs.factory import make_terrain_env
    from semloco.envs.tasks import LOOK_AHEAD_M
    from semloco.envs.wrappers import RecoverFromFailures

    data = DemoDataset(demos).load(images=False)
    trail = trail or str(data["trail"][0])
    w, h = policy.image_size
    terrain_seed = EVALUATION.seed(seed)
    env = RecoverFromFailures(
        make_terrain_env(
            trail=trail, image_size=(w, h), terrain_seed=terrain_seed, profile=profile, looks=looks
        )
    )
    base = env.unwrapped
    spec = base.task.trail
    by_seg: dict[int, list[float]] = {}
    try:
        obs, info = env.reset(seed=seed)
        bar = tqdm(total=round(spec.length_m), unit="m", desc="closed loop", disable=not progress)
        done = False
        while not done:
            speed = policy(obs["image"])
            seg = int(spec.segment_index(min(info["x_m"] + LOOK_AHEAD_M, spec.length_m - 1e-6)))
            by_seg.setdefault(seg, []).append(speed)
            obs, _, terminated, truncated, info = env.step(np.array([speed, 0.0], np.float32))
            done = terminated or truncated
            bar.n = round(info["distance_m"])
            bar.refresh()
        bar.close()
        failures, time_s, failure_log = info["failures"], info["time_s"], info["failure_log"]
    finally:
        env.close()
    demo_seg = {}
    for s in np.unique(data["segment"]):
        demo_seg[int(s)] = float(
            np.mean(np.clip(data["speed_cmd_mps"][data["segment"] == s], *SPEED_CLIP_MPS))
        )
    segs = sorted(set(by_seg) & set(demo_seg))
    d = np.array([demo_seg[s] for s in segs])
    p = np.array([np.mean(by_seg[s]) for s in segs])
    return ClosedLoopResult(
        trail=spec.name,
        r2=round(r_squared(p, d), 4),
        failures=int(failures),
        failure_log=tuple(Failure.from_json(f) for f in failure_log),
        time_s=round(float(time_s), 1),
        segments=tuple(
            SegmentSpeed(
                segment=s,
                terrain=spec.segments[s].terrain,
                demonstrator_mps=round(float(a), 4),
                policy_mps=round(float(b), 4),
            )
            for s, a, b in zip(segs, d, p, strict=True)
        ),
        terrain_seed=terrain_seed,
        profile=profile,
    )
