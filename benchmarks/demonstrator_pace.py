"""The scripted demonstrator's time on the test trail under other caution settings, on
calibration seeds (the operator's pace is an input of the method, set against the paper's
operator's 10 min; the evaluation seeds of Table 1 are never walked here).

Run it from the repository with the project's venv python::

    python benchmarks/demonstrator_pace.py --caution 0.9 --caution-gravel-grass 0.7 \\
        --seeds 0 1 --out runs/pace/c0.9_0.7.json

Each seed ``k`` walks ``paper_test_trail`` on calibration terrain seed ``k`` with the
demonstrator's noise drawn from ``k``, steered as in the trail benchmark. Per walk: the time,
the failures and the mean speed on each class. The JSON written holds this command; a file
that exists is refused rather than overwritten.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from semloco.bench.trail import TrailRun, run_one
from semloco.demos import DemonstratorConfig
from semloco.policies.skills import Demonstrator
from semloco.terrain.seeds import CALIBRATION

TRAIL = "paper_test_trail"


def walk(config: DemonstratorConfig, seed: int) -> dict:
    """One calibration walk of the test trail by the demonstrator with ``config``."""
    name = f"demonstrator-caution{config.caution:g}"
    policy = Demonstrator(name, config, seed=seed)
    run = TrailRun(name, TRAIL, seed, terrain_seed=CALIBRATION.seed(seed), instance=policy)
    result = run_one(run)
    return {
        "seed": seed,
        "terrain_seed": run.terrain_seed,
        "time_min": round(result.traversal_time_s / 60.0, 3),
        "completed": result.completed,
        "failures": result.failures,
        "failure_kinds": [f"{f.kind} on {f.terrain}" for f in result.failure_log],
        "speed_by_terrain_mps": result.speed_by_terrain_mps,
        "wall_s": result.wall_s,
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--caution", type=float, required=True)
    ap.add_argument("--caution-gravel-grass", type=float, required=True)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    if args.out.exists():
        ap.error(f"{args.out} exists; choose another --out")
    other = args.caution_gravel_grass
    config = DemonstratorConfig(caution=args.caution, caution_by_class=(("gravel", other), ("grass", other)))
    walks = [walk(config, seed) for seed in args.seeds]
    given = sys.argv[1:] if argv is None else argv
    report = {
        "command": f"python benchmarks/demonstrator_pace.py {shlex.join(given)}",
        "trail": TRAIL,
        "seed_range": CALIBRATION.name,
        "caution": args.caution,
        "caution_gravel_grass": other,
        "mean_time_min": round(sum(w["time_min"] for w in walks) / len(walks), 3),
        "failures": sum(w["failures"] for w in walks),
        "walks": walks,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=1) + "\n")
    summary = ("caution", "caution_gravel_grass", "mean_time_min", "failures")
    print(json.dumps({k: report[k] for k in summary}))


if __name__ == "__main__":
    main()
