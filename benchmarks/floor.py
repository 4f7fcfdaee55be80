"""A policy's failures per km over stored trail runs: the floor of issue 32's item 5.

Run it from the repository with the project's venv python::

    python benchmarks/floor.py RUN_DIR [RUN_DIR ...] --policies SPEC[,SPEC ...] --out FILE

Each ``RUN_DIR`` is the ``runs/`` folder of a `semloco bench trail` or `semloco bench unseen`
report folder (``OUT/runs``), where every walk is stored as it ends. The runs of each policy
named are pooled over every trail they walked; a (trail, seed) found in two folders is counted
once. The runs pooled must have been walked the same way: one robot profile, one steering, one
controller digest, one checkpoint digest per policy, one physics digest per trail; otherwise
the script stops and names what differs. For each policy, and for each of its trails, the JSON
written holds the runs, the failures, the kilometres walked (start to end of each path) and the
failures per km with the exact 95 % Poisson interval (`semloco.bench.trail_report.failures_per_km`), and
every run's failures as the failure judge logged them.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from semloco.bench.results import TrailResult
from semloco.bench.trail_report import failures_per_km


def read_runs(run_dirs: Sequence[Path], policies: Sequence[str]) -> dict[str, list[TrailResult]]:
    """Policy → its stored runs in ``run_dirs``, one per (trail, seed), in trail and seed order."""
    found: dict[str, dict[tuple[str, int], TrailResult]] = {p: {} for p in policies}
    for run_dir in run_dirs:
        if not run_dir.is_dir():
            raise SystemExit(f"{run_dir}: not a folder (give a report folder's runs/)")
        for path in sorted(run_dir.glob("*.json")):
            stored = json.loads(path.read_text())
            if not isinstance(stored, dict) or "result" not in stored:
                raise SystemExit(f"{path}: not a stored run (no 'result')")
            result = stored["result"]
            if result.get("policy") in found:
                run = TrailResult.from_json(result)
                found[run.policy].setdefault((run.trail, run.seed), run)
    missing = [p for p, runs in found.items() if not runs]
    if missing:
        raise SystemExit(f"no stored runs of {missing} in {[str(d) for d in run_dirs]}")
    return {p: [runs[k] for k in sorted(runs)] for p, runs in found.items()}


def check_walked_alike(policy: str, runs: Sequence[TrailResult]) -> None:
    """Stop, naming the setting, where ``runs`` were not all walked the same way."""
    keys = {
        "profile": {r.profile for r in runs},
        "steering": {r.steering for r in runs},
        "controller": {r.controller for r in runs},
        "checkpoint": {r.checkpoint for r in runs},
    }
    for trail in {r.trail for r in runs}:
        keys[f"physics of {trail}"] = {r.physics for r in runs if r.trail == trail}
    mixed = {k: sorted(map(str, v)) for k, v in keys.items() if len(v) > 1}
    if mixed:
        raise SystemExit(f"{policy}: its runs were walked in different settings: {mixed}")


def rate_json(runs: Sequence[TrailResult]) -> dict:
    """Runs, failures, km and failures per km [95 %] of ``runs``, as a trail report counts them."""
    metres = sum(r.walked_m for r in runs)
    failures = sum(r.failures for r in runs)
    rate = failures_per_km(failures, metres)
    return {
        "runs": len(runs),
        "failures": failures,
        "km": round(metres / 1000.0, 3),
        "per_km": rate["failures_per_km"],
        "low_per_km": rate["failures_per_km_low"],
        "high_per_km": rate["failures_per_km_high"],
    }


def floor_json(policy: str, runs: Sequence[TrailResult]) -> dict:
    """One policy's pooled rate, its rate per trail and its run list."""
    trails = list(dict.fromkeys(r.trail for r in runs))
    return {
        **rate_json(runs),
        "controller": runs[0].controller,
        "checkpoint": runs[0].checkpoint,
        "by_trail": {t: rate_json([r for r in runs if r.trail == t]) for t in trails},
        "run_list": [
            {
                "trail": r.trail,
                "seed": r.seed,
                "walked_m": round(r.walked_m, 1),
                "failures": r.failures,
                "completed": r.completed,
                "time_min": round(r.traversal_time_s / 60.0, 2),
                "failure_log": [f.to_json() for f in r.failure_log],
            }
            for r in runs
        ],
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dirs", nargs="+", type=Path, metavar="RUN_DIR")
    parser.add_argument("--policies", required=True, help="comma-separated policy specs, as walked")
    parser.add_argument("--out", required=True, type=Path, help="the JSON to write")
    args = parser.parse_args(argv)
    policies = [p for p in args.policies.split(",") if p]
    found = read_runs(args.run_dirs, policies)
    for policy, runs in found.items():
        check_walked_alike(policy, runs)
    data = {
        "command": shlex.join(["python", "benchmarks/floor.py", *map(str, argv or sys.argv[1:])]),
        "policies": {p: floor_json(p, runs) for p, runs in found.items()},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    for policy, d in data["policies"].items():
        print(f"{policy}: {d['runs']} runs, {d['km']} km, {d['failures']} failures, "
              f"{d['per_km']} per km [{d['low_per_km']}, {d['high_per_km']}]")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
