"""What multisampling costs the front camera, and how much it changes the frames.

Run it from the repository with the project's venv python::

    python benchmarks/camera_samples.py [--trail paper_test_trail] [--samples 0 4] [--frames 20]
        [--places 5] [--out build/camera-samples.json]

For each ``samples`` value it builds the env's front camera with that many MSAA samples
(`EnvConfig.camera_samples`), renders ``frames`` frames at each of ``places`` spots along the
trail (the robot standing there, the same spots for every value) and reports the median time of
`MujocoCamera.read` and, against the first value, the mean and largest absolute difference of
the RGB frames (grey levels of 255) and the share of pixels that differ.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from semloco.envs import EnvConfig, make_terrain_env

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import machine_info, write_report


def measure(trail: str, samples: int, frames: int, places: int) -> tuple[float, list[np.ndarray]]:
    """Median read time (ms) and one frame per place, with ``samples`` MSAA samples."""
    env = make_terrain_env(config=EnvConfig(trail=trail, camera=True, camera_samples=samples))
    try:
        times, images = [], []
        length = env.trail.length_m
        for k in range(places):
            env.reset(seed=0, options={"x_m": float(2.0 + k * (length - 10.0) / max(places, 1))})
            for _ in range(frames):
                t0 = time.perf_counter()
                frame = env.camera.read()
                times.append(time.perf_counter() - t0)
            images.append(frame.rgb.astype(np.int16))
        return 1e3 * float(np.median(times)), images
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trail", default="paper_test_trail")
    parser.add_argument("--samples", type=int, nargs="+", default=[0, 4])
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--places", type=int, default=5)
    parser.add_argument("--out", type=Path, default=Path("build/camera-samples.json"))
    args = parser.parse_args(argv)
    if args.frames < 1 or args.places < 1:
        parser.error("--frames and --places must be ≥ 1")
    rows, reference = [], None
    for samples in args.samples:
        ms, images = measure(args.trail, samples, args.frames, args.places)
        row = {"samples": samples, "read_ms_median": round(ms, 2)}
        if reference is None:
            reference = images
        else:
            diff = np.abs(np.stack(images) - np.stack(reference))
            row["vs_samples"] = args.samples[0]
            row["mean_abs_diff_grey"] = round(float(diff.mean()), 3)
            row["max_abs_diff_grey"] = int(diff.max())
            row["pixels_differing_pct"] = round(100.0 * float((diff.max(axis=-1) > 0).mean()), 2)
        rows.append(row)
        print(row)
    report = {
        "command": ["python", "benchmarks/camera_samples.py", *(argv or sys.argv[1:])],
        "trail": args.trail,
        "frames_per_place": args.frames,
        "places": args.places,
        "machine": machine_info(),
        "rows": rows,
    }
    write_report(args.out, report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
