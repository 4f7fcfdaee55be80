"""Do two semloco trees walk a trail benchmark alike? Failures, places and times, run by run.

Run it from the repository with the project's venv python::

    python benchmarks/trail_equivalence.py [--ref 96b0be5] [--trail mixed_short]
        [--policies fixed-slow,fixed-fast,oracle] [--repeats 2] [--workers 2]
        [--out build/trail-equivalence.json]

Each tree runs ``semloco bench trail --trail T --policies P --repeats N --workers W --json``
into a fresh folder (nothing resumed), the reference first, with `compare.py`'s worktree and
environment. The report pairs the runs by (policy, seed): traversal times and their
new/old ratio, the failures' kinds and places, motor work, and the wall time of each tree.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import (
    ROOT,
    Tree,
    checkout_sha,
    machine_info,
    ref_worktree,
    resolve_ref,
    run_cli_json,
    write_report,
)

DEFAULT_REF = "96b0be5"  # the last commit before the compiled kernels


def run_trail(python: str, tree: Tree, args: argparse.Namespace) -> tuple[list[dict], float]:
    """The runs of one tree's trail benchmark (policy, seed, time, failures) and its wall time."""
    cli_args = [
        *("bench", "trail", "--trail", args.trail, "--policies", args.policies),
        *("--repeats", str(args.repeats), "--workers", str(args.workers)),
    ]
    report, wall_s = run_cli_json(python, tree, cli_args, "trail-equivalence-")
    runs = [
        {
            "policy": run["policy"],
            "seed": run["seed"],
            "completed": run["completed"],
            "traversal_time_s": run["traversal_time_s"],
            "failures": [(f["kind"], f["x_m"]) for f in run["failure_log"]],
            "energy_j": run["energy_j"],
        }
        for run in report["runs"]
    ]
    return runs, wall_s


def pair_runs(old: list[dict], new: list[dict]) -> list[dict]:
    """One row per (policy, seed): both trees' figures and whether the failures agree."""
    by_key = {(r["policy"], r["seed"]): r for r in old}
    rows = []
    for run in new:
        ref = by_key[(run["policy"], run["seed"])]
        t_old, t_new = ref["traversal_time_s"], run["traversal_time_s"]
        rows.append(
            {
                "policy": run["policy"],
                "seed": run["seed"],
                "time_s": {"old": t_old, "new": t_new},
                "time_ratio": None if not (t_old and t_new) else round(t_new / t_old, 4),
                "failures": {"old": ref["failures"], "new": run["failures"]},
                "same_failure_kinds": [k for k, _ in ref["failures"]] == [k for k, _ in run["failures"]],
                "energy_j": {"old": ref["energy_j"], "new": run["energy_j"]},
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ref", default=DEFAULT_REF, help="the old commit (default: %(default)s)")
    parser.add_argument("--trail", default="mixed_short")
    parser.add_argument("--policies", default="fixed-slow,fixed-fast,oracle")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "trail-equivalence.json")
    parser.add_argument("--python", default=sys.executable)
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.workers < 1:
        parser.error("--repeats and --workers must be ≥ 1")
    sha = resolve_ref(ROOT, args.ref)
    old = Tree("old", ref_worktree(ROOT, sha, ROOT / "build"), sha)
    new = Tree("new", ROOT, checkout_sha(ROOT))
    old_runs, old_wall = run_trail(args.python, old, args)
    new_runs, new_wall = run_trail(args.python, new, args)
    rows = pair_runs(old_runs, new_runs)
    report = {
        "command": [Path(args.python).name, "benchmarks/trail_equivalence.py", *(argv or sys.argv[1:])],
        "bench": f"semloco bench trail --trail {args.trail} --policies {args.policies} "
        f"--repeats {args.repeats} --workers {args.workers} --json",
        "ref": args.ref,
        "ref_sha": sha,
        "new_sha": new.sha,
        "machine": machine_info(),
        "wall_s": {
            "old": round(old_wall, 1),
            "new": round(new_wall, 1),
            "ratio": round(new_wall / old_wall, 3),
        },
        "runs": rows,
    }
    write_report(args.out, report)
    for r in rows:
        print(
            f"{r['policy']:12s} seed {r['seed']}: {r['time_s']['old']} → {r['time_s']['new']} s "
            f"(ratio {r['time_ratio']}), failures {len(r['failures']['old'])} → {len(r['failures']['new'])}"
        )
    print(f"wall {old_wall:.0f} s → {new_wall:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
