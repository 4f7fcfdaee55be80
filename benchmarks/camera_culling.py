"""What culling the terrain tiles outside the camera's view saves on an env step.

Run it from the repository with the project's venv python::

    python benchmarks/camera_culling.py [--steps 40] [--rounds 3] [--out build/camera-culling.json]

`semloco.sensors.camera.MujocoCamera` leaves the height-field tiles wholly outside the view out
of each frame's scene (the frame is the same pixel for pixel: `tests/test_field_env.py`). Each
round builds two copies of the field env (``road_around_deep_grass``) and two of the trail env
(``falls_asphalt``), one of each with culling switched off (``camera.cull_geoms`` emptied),
and walks them at 1 m/s straight ahead in turn, step by step, so that the machine's load falls
on both alike; the report gives each env's median step time with and without culling, and
their ratio.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from semloco.envs import make_field_env, make_terrain_env

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import machine_info, write_report


def paired_step_times_s(make, steps: int) -> tuple[list[float], list[float]]:
    """Step times (s) of two envs from ``make``, culling on and off, stepped in turn (three
    untimed warm-up steps; a failure's reset is not timed)."""
    culled, plain = make(), make()
    plain.camera.cull_geoms = np.zeros(0, int)
    action = np.array([1.0, 0.0], np.float32)
    times: tuple[list[float], list[float]] = ([], [])
    try:
        for env in (culled, plain):
            env.reset(seed=0)
        for k in range(steps + 3):
            for env, out in zip((culled, plain), times, strict=True):
                t0 = time.perf_counter()
                *_, terminated, truncated, _ = env.step(action)
                if k >= 3:
                    out.append(time.perf_counter() - t0)
                if terminated or truncated:
                    env.reset(seed=1)
    finally:
        culled.close()
        plain.close()
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("build/camera-culling.json"))
    args = parser.parse_args()
    envs = {
        "field road_around_deep_grass": lambda: make_field_env(field="road_around_deep_grass"),
        "trail falls_asphalt": lambda: make_terrain_env(trail="falls_asphalt"),
    }
    rows = []
    for name, make in envs.items():
        culled, plain = [], []
        for _ in range(args.rounds):
            a, b = paired_step_times_s(make, args.steps)
            culled += a
            plain += b
        row = {
            "env": name,
            "step_ms_culled": round(1e3 * float(np.median(culled)), 2),
            "step_ms_not_culled": round(1e3 * float(np.median(plain)), 2),
        }
        row["ratio"] = round(row["step_ms_culled"] / row["step_ms_not_culled"], 3)
        rows.append(row)
        culled_ms, plain_ms = row["step_ms_culled"], row["step_ms_not_culled"]
        print(f"{name}: {culled_ms} ms culled, {plain_ms} ms not, ratio {row['ratio']}")
    write_report(
        args.out,
        {
            "command": ["python", "benchmarks/camera_culling.py", *sys.argv[1:]],
            "steps": args.steps,
            "rounds": args.rounds,
            "machine": machine_info(),
            "envs": rows,
        },
    )


if __name__ == "__main__":
    main()
