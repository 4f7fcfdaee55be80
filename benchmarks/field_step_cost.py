"""What a step of the field env costs against a step of the trail env, on the same class.

Run it from the repository with the project's venv python::

    python benchmarks/field_step_cost.py
        [--pairs falls_grass:open_meadow falls_asphalt:road_around_deep_grass]
        [--steps 40] [--rounds 3] [--no-camera] [--out build/field-step-cost.json]

Each pair is ``TRAIL:FIELD``: the trail (a fall-rate course, 60 m of one class) and the
field's start cell are of the same class, so the physics under the feet is alike and the difference is the
world (a 2-D window of tiles against the trail's strip). Each round builds both envs, walks
``steps`` skill periods at 1 m/s straight ahead with each (the camera rendering every step
unless ``--no-camera``), the two in turn, and keeps the median step time; the report gives
each pair's medians over rounds and their ratio field / trail.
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


def step_time_s(env, steps: int) -> float:
    """Median wall time of one ``env.step`` walking 1 m/s ahead, after three warm-up steps (a
    failure's reset is not timed)."""
    env.reset(seed=0)
    action = np.array([1.0, 0.0], np.float32)
    for _ in range(3):
        env.step(action)
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        *_, terminated, truncated, _ = env.step(action)
        times.append(time.perf_counter() - t0)
        if terminated or truncated:  # a rare fall: stand up again, untimed, and walk on
            env.reset(seed=1)
    env.close()
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--pairs", nargs="+", default=["falls_grass:open_meadow", "falls_asphalt:road_around_deep_grass"]
    )
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--no-camera", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("build/field-step-cost.json"))
    args = parser.parse_args()
    camera = not args.no_camera
    rows = []
    for pair in args.pairs:
        trail, _, field = pair.partition(":")
        trail_s, field_s = [], []
        for _ in range(args.rounds):
            trail_s.append(step_time_s(make_terrain_env(trail=trail, camera=camera), args.steps))
            field_s.append(step_time_s(make_field_env(field=field, camera=camera), args.steps))
        row = {
            "trail": trail,
            "field": field,
            "trail_step_ms": round(1e3 * float(np.median(trail_s)), 2),
            "field_step_ms": round(1e3 * float(np.median(field_s)), 2),
            "rounds_trail_ms": [round(1e3 * t, 2) for t in trail_s],
            "rounds_field_ms": [round(1e3 * t, 2) for t in field_s],
        }
        row["ratio"] = round(row["field_step_ms"] / row["trail_step_ms"], 3)
        rows.append(row)
        print(
            f"{trail} → {field}: {row['trail_step_ms']} ms, {row['field_step_ms']} ms, ratio {row['ratio']}"
        )
    write_report(
        args.out,
        {
            "command": ["python", "benchmarks/field_step_cost.py", *sys.argv[1:]],
            "camera": camera,
            "steps": args.steps,
            "rounds": args.rounds,
            "machine": machine_info(),
            "pairs": rows,
        },
    )


if __name__ == "__main__":
    main()
