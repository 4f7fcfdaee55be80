"""Trail-benchmark throughput at several worker counts, and whether the results depend on it.

Run it from the repository with the project's venv python::

    python benchmarks/throughput.py [--trail paper_test_trail] [--policies fixed-slow,fixed-fast]
        [--workers 1 2] [--out build/throughput.json]

Each worker count runs ``semloco bench trail --trail T --policies P --workers W --json`` into a
fresh folder (nothing resumed). The report gives the wall time and runs per hour of each, and
whether every run's results (times, failures and their places, speeds, motor work) are the
same whatever the worker count.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import ROOT, Tree, checkout_sha, machine_info, run_cli_json, write_report

TIMING_KEYS = {"wall_s"}  # what may differ between worker counts


def run_bench(python: str, tree: Tree, trail: str, policies: str, workers: int) -> tuple[dict, float]:
    args = ["bench", "trail", "--trail", trail, "--policies", policies, "--workers", str(workers)]
    return run_cli_json(python, tree, args, "throughput-")


def results_of(report: dict) -> list[dict]:
    """Every run's results without its timing, in a fixed order."""
    runs = [{k: v for k, v in run.items() if k not in TIMING_KEYS} for run in report["runs"]]
    return sorted(runs, key=lambda r: (r["policy"], r["seed"]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trail", default="paper_test_trail")
    parser.add_argument("--policies", default="fixed-slow,fixed-fast")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "throughput.json")
    parser.add_argument("--python", default=sys.executable)
    args = parser.parse_args(argv)
    if min(args.workers) < 1:
        parser.error("--workers must be ≥ 1")
    tree = Tree("new", ROOT, checkout_sha(ROOT))
    counts, first = {}, None
    identical = True
    for workers in args.workers:
        report, wall_s = run_bench(args.python, tree, args.trail, args.policies, workers)
        runs = results_of(report)
        first = runs if first is None else first
        identical = identical and runs == first
        counts[str(workers)] = {
            "wall_s": round(wall_s, 1),
            "runs": len(runs),
            "runs_per_hour": round(3600.0 * len(runs) / wall_s, 2),
        }
        print(f"--workers {workers}: {counts[str(workers)]}")
    out = {
        "command": ["python", "benchmarks/throughput.py", *(argv or sys.argv[1:])],
        "bench": f"semloco bench trail --trail {args.trail} --policies {args.policies} --workers W --json",
        "commit": tree.sha,
        "machine": machine_info(),
        "workers": counts,
        "results_identical_across_worker_counts": identical,
        "runs": first,
    }
    write_report(args.out, out)
    print(f"identical across worker counts: {identical}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
