"""What each part of the camera's share of an env step buys: variants side by side, in ms.

Run it from the repository with the project's venv python::

    python benchmarks/env_step_variants.py [--steps 240] [--trail paper_test_trail]
                                           [--out build/env-step-variants.json]

One env (``semloco/A1Terrain-v0`` on the trail, 424×240 camera) walks at 1 m/s straight ahead
with one front camera per variant; the variants take turns step by step, in a rotated order
each round, so that whatever else loads the machine loads them alike and
all walk the same ground (the physics does not depend on the camera). Each variant's median
step time is reported, with its ratio to the first. The variants add one change at a time:

- ``inline-tiles``: the frame drawn on the stepping thread, the terrain tiles outside the view
  culled (the camera before issue 31);
- ``inline-all``: the robot's own geoms and sites culled too;
- ``thread``: the frame drawn on the camera's GL thread while the step's terms are worked out,
  no height-field uploads during the ticks;
- ``thread-prefetch``: rewritten tiles uploaded on the GL thread during the ticks as well (the
  default);
- ``no-camera``: no frame, for scale.

Every camera's frame of a step is checked equal to the others' (each draws the same instant).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import semloco  # noqa: F401  (registers the env ids, picks the GL back end)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import machine_info, write_report

VARIANTS = ("inline-tiles", "inline-all", "thread", "thread-prefetch", "no-camera")


def cameras(env) -> dict:
    """One front camera per variant (None: no frame), built on ``env``'s backend."""
    backend, world, made = env.backend, env.world, {}
    for variant in VARIANTS[:-1]:
        backend._camera, backend.camera_thread = None, variant.startswith("thread")
        camera = made[variant] = backend.camera
        if variant == "inline-tiles":
            camera.cull_geoms, camera.cull_sites = np.asarray(world.tile_geoms, int), np.zeros(0, int)
        if variant == "thread":
            camera.prefetch = lambda: None
    return {**made, "no-camera": None}


def walk(env, cams: dict, steps: int) -> tuple[dict[str, list[float]], bool]:
    """Step times (s) of every variant, taking turns; whether their frames agreed."""
    names = list(cams)
    times: dict[str, list[float]] = {v: [] for v in names}
    same, action = True, np.array([1.0, 0.0], np.float32)
    env.reset(seed=0)
    for k in range(steps + 3):
        variant = names[(k + k // len(names)) % len(names)]  # each round in a rotated order
        env.backend._camera, env._camera_on = cams[variant], cams[variant] is not None
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        if k >= 3:  # warm-up: the first frames upload every tile
            times[variant].append(time.perf_counter() - t0)
        frames = {c.read().rgb.tobytes() for c in cams.values() if c is not None}
        same &= len(frames) == 1
        if terminated or truncated:
            env.reset(seed=1)
    return times, same


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=240)
    parser.add_argument("--trail", default="paper_test_trail")
    parser.add_argument("--out", type=Path, default=Path("build/env-step-variants.json"))
    args = parser.parse_args()
    env = gym.make("semloco/A1Terrain-v0", trail=args.trail).unwrapped
    cams = cameras(env)
    try:
        times, same = walk(env, cams, args.steps)
    finally:
        env.backend._camera = None
        for camera in cams.values():
            if camera is not None:
                camera.close()
        env.close()
    base = float(np.median(times[VARIANTS[0]]))
    rows = []
    for variant in VARIANTS:
        median = float(np.median(times[variant]))
        row = {"variant": variant, "steps": len(times[variant]), "step_ms_median": round(1e3 * median, 2)}
        rows.append({**row, "vs_first": round(median / base, 3)})
        print(f"{variant:16s} {rows[-1]['step_ms_median']:7.2f} ms  {rows[-1]['vs_first']:.3f} of the first")
    print("frames identical across the variants:", same)
    report = {
        "command": ["python", *sys.argv],
        "trail": args.trail,
        "machine": machine_info(),
        "frames_identical": same,
        "rows": rows,
        "loadavg_end": list(os.getloadavg()),
    }
    write_report(args.out, report)


if __name__ == "__main__":
    main()
