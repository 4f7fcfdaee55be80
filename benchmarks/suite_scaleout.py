"""A suite's figures serially, on local workers and on a local Ray cluster: the same.

Runs ``paper-v1 --quick`` for the given policies three ways (one worker in this process, N
local processes, a Ray started here with ``ray_address="local"``) into fresh folders and stores
the figures of each, whether they are equal, and the wall time of each, in one JSON file.

    python benchmarks/suite_scaleout.py --policies fixed-slow,fixed-fast --workers 2 \
        --out docs/results/suite_scaleout.json
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from semloco.bench.provenance import provenance
from semloco.bench.suite import run_suite


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="paper-v1")
    parser.add_argument("--policies", default="fixed-slow,fixed-fast")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    policies = [p for p in args.policies.split(",") if p]
    ways = {
        "serial": {"workers": 1},
        f"workers_{args.workers}": {"workers": args.workers},
        "ray_local": {"ray_address": "local"},
    }
    results, walls = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, kw in ways.items():
            started = time.perf_counter()
            results[name] = run_suite(args.suite, policies, Path(tmp) / name, quick=True, **kw)
            walls[name] = round(time.perf_counter() - started, 1)
    first = next(iter(results.values()))
    same = all(
        r["figures"] == first["figures"] and r["version"] == first["version"] for r in results.values()
    )
    record = {
        "command": f"python benchmarks/suite_scaleout.py --suite {args.suite} --policies {args.policies} "
        f"--workers {args.workers} --out {args.out}",
        "suite": first["version"],
        "policies": policies,
        "figures_identical": same,
        "wall_s": walls,
        "figures": first["figures"],
        "provenance": provenance({"suite": args.suite, "quick": True}),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=2))
    print(json.dumps({"figures_identical": same, "wall_s": walls}))


if __name__ == "__main__":
    main()
