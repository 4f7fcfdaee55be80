"""Trail-benchmark throughput at several worker counts, and whether the results depend on it.

Run it from the repository with the project's venv python::

    python benchmarks/throughput.py [--trail paper_test_trail] [--policies fixed-slow,fixed-fast]
        [--repeats 1] [--workers 1 2] [--ray] [--out build/throughput.json]

Each worker count runs ``semloco bench trail --trail T --policies P --repeats N --workers W
--json`` into a fresh folder (nothing resumed); ``--ray`` adds a run on a local Ray cluster
(``--ray local``, started by the bench, its start included in the wall time). The report gives
the wall time and runs per hour of each, and whether every run's results (times, failures and
their places, speeds, motor work) are the same whatever ran them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import ROOT, Tree, checkout_sha, machine_info, run_cli_json, write_report

TIMING_KEYS = {"wall_s"}  # what may differ between worker counts


def run_bench(python: str, tree: Tree, trail: str, policies: str, how: list[str]) -> tuple[dict, float]:
    args = ["bench", "trail", "--trail", trail, "--policies", policies, *how]
    return run_cli_json(python, tree, args, "throughput-")


def results_of(report: dict) -> list[dict]:
    """Every run's results without its timing, in a fixed order."""
    runs = [{k: v for k, v in run.items() if k not in TIMING_KEYS} for run in report["runs"]]
    return sorted(runs, key=lambda r: (r["policy"], r["seed"]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trail", default="paper_test_trail")
    parser.add_argument("--policies", default="fixed-slow,fixed-fast")
    parser.add_argument("--repeats", type=int, default=1, help="seeds per policy")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--ray", action="store_true", help="also on a local Ray cluster")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "throughput.json")
    parser.add_argument("--python", default=sys.executable)
    args = parser.parse_args(argv)
    if min(args.workers) < 1 or args.repeats < 1:
        parser.error("--workers and --repeats must be ≥ 1")
    tree = Tree("new", ROOT, checkout_sha(ROOT))
    counts, first = {}, None
    identical = True
    ways = {str(w): ["--workers", str(w)] for w in args.workers}
    if args.ray:
        ways["ray"] = ["--ray", "local"]
    for name, how in ways.items():
        report, wall_s = run_bench(
            args.python, tree, args.trail, args.policies, [*how, "--repeats", str(args.repeats)]
        )
        runs = results_of(report)
        first = runs if first is None else first
        identical = identical and runs == first
        counts[name] = {
            "wall_s": round(wall_s, 1),
            "runs": len(runs),
            "runs_per_hour": round(3600.0 * len(runs) / wall_s, 2),
        }
        print(f"{' '.join(how)}: {counts[name]}")
    out = {
        "command": ["python", "benchmarks/throughput.py", *(argv or sys.argv[1:])],
        "bench": f"semloco bench trail --trail {args.trail} --policies {args.policies} "
        f"--repeats {args.repeats} (--workers W | --ray local) --json",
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
