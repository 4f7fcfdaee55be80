"""Do two semloco trees walk a trail benchmark alike? Failures, places and times, run by run.

Run it from the repository with the project's venv python::

    python benchmarks/trail_equivalence.py [--ref 96b0be5] [--trail mixed_short]
        [--policies fixed-slow,fixed-fast,oracle] [--repeats 2] [--workers 2]
        [--old-controller TOML] [--new-controller TOML] [--out build/trail-equivalence.json]

Each tree runs ``semloco bench trail --trail T --policies P --repeats N --workers W --json``
into a fresh folder (nothing resumed), the reference first, with `compare.py`'s worktree and
environment. ``--ref self`` compares this tree with itself, e.g. under two controller files
(``--old-controller``, ``--new-controller``: the ``--controller`` of each side's bench).

The report pairs the runs by (policy, seed): traversal times and their new/old ratio, the
failures' kinds and places, motor work, and the wall time of each tree. Per policy it states
what a change of the closed loop's details may move, as means with intervals: the mean
traversal time and motor work of each side with its 95 % Student-t interval and the 95 %
(Welch) interval of their difference, and each side's failures per 100 m with its exact
Poisson interval and the exact conditional test of the two counts. ``equivalent`` holds when
every difference interval contains 0 and the failure test's p-value is above 0.05.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from pathlib import Path

from scipy import stats

from semloco.bench.stats import poisson_rate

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


SELF = "self"
"""``--ref`` naming this tree itself (no worktree)."""


def run_trail(
    python: str, tree: Tree, args: argparse.Namespace, controller: Path | None = None
) -> tuple[list[dict], float]:
    """The runs of one tree's trail benchmark (policy, seed, time, failures) and its wall time."""
    cli_args = [
        *("bench", "trail", "--trail", args.trail, "--policies", args.policies),
        *("--repeats", str(args.repeats), "--workers", str(args.workers)),
        *(("--controller", str(controller.resolve())) if controller else ()),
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
            "distance_m": run["trail_length_m"],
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


def mean_interval(values: list[float], level: float = 0.95) -> dict:
    """The mean of ``values`` with its Student-t interval (the mean alone for one value)."""
    mean = statistics.fmean(values)
    if len(values) < 2:
        return {"mean": round(mean, 3), "low": None, "high": None, "n": len(values)}
    half = stats.t.ppf(0.5 + level / 2, len(values) - 1) * statistics.stdev(values) / math.sqrt(len(values))
    low, high = round(mean - half, 3), round(mean + half, 3)
    return {"mean": round(mean, 3), "low": low, "high": high, "n": len(values)}


def welch_difference(old: list[float], new: list[float], level: float = 0.95) -> dict:
    """new − old: the difference of the means with its Welch interval."""
    diff = statistics.fmean(new) - statistics.fmean(old)
    var_old, var_new = statistics.variance(old) / len(old), statistics.variance(new) / len(new)
    se = math.sqrt(var_old + var_new)
    if se == 0.0:
        return {"diff": round(diff, 3), "low": round(diff, 3), "high": round(diff, 3)}
    dof = se**4 / (var_old**2 / (len(old) - 1) + var_new**2 / (len(new) - 1))
    half = stats.t.ppf(0.5 + level / 2, dof) * se
    return {"diff": round(diff, 3), "low": round(diff - half, 3), "high": round(diff + half, 3)}


def failure_rates(old: list[dict], new: list[dict]) -> dict:
    """Each side's failures per 100 m with its Poisson interval, and the two-sided exact test
    of the counts given their sum (binomial, in proportion to the metres walked)."""
    out = {}
    counts = []
    for label, runs in (("old", old), ("new", new)):
        k = sum(len(r["failures"]) for r in runs)
        metres = sum(r["distance_m"] for r in runs)
        rate = poisson_rate(k, metres)
        out[label] = {
            "failures": k,
            "distance_m": round(metres, 1),
            "per_100m": round(rate.rate, 3),
            "low": round(rate.low, 3),
            "high": round(rate.high, 3),
        }
        counts.append((k, metres))
    (k_old, m_old), (k_new, m_new) = counts
    total = k_old + k_new
    share_new = m_new / (m_old + m_new)
    out["p_value"] = 1.0 if total == 0 else round(float(stats.binomtest(k_new, total, share_new).pvalue), 4)
    return out


def summarize_policies(rows: list[dict], old: list[dict], new: list[dict]) -> dict:
    """Per policy: times and motor work as means with intervals, their differences, failures."""
    out = {}
    for policy in dict.fromkeys(r["policy"] for r in rows):
        runs_old = [r for r in old if r["policy"] == policy]
        runs_new = [r for r in new if r["policy"] == policy]
        entry: dict = {"runs": len(runs_new)}
        for key in ("traversal_time_s", "energy_j"):
            a = [r[key] for r in runs_old if r[key] is not None]
            b = [r[key] for r in runs_new if r[key] is not None]
            entry[key] = {"old": mean_interval(a), "new": mean_interval(b)}
            if len(a) > 1 and len(b) > 1:
                entry[key]["difference"] = welch_difference(a, b)
        entry["failures"] = failure_rates(runs_old, runs_new)
        diffs = [entry[k].get("difference") for k in ("traversal_time_s", "energy_j")]
        entry["equivalent"] = bool(
            all(d is not None and d["low"] <= 0.0 <= d["high"] for d in diffs)
            and (entry["failures"]["p_value"] > 0.05)
        )
        out[policy] = entry
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ref", default=DEFAULT_REF, help="the old commit (default: %(default)s)")
    parser.add_argument("--trail", default="mixed_short")
    parser.add_argument("--policies", default="fixed-slow,fixed-fast,oracle")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "trail-equivalence.json")
    parser.add_argument("--python", default=sys.executable)
    parser.add_argument("--old-controller", type=Path, help="the old side's `--controller` TOML")
    parser.add_argument("--new-controller", type=Path, help="the new side's `--controller` TOML")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.workers < 1:
        parser.error("--repeats and --workers must be ≥ 1")
    for path in (args.old_controller, args.new_controller):
        if path is not None and not path.is_file():
            parser.error(f"no controller file {path}")
    new = Tree("new", ROOT, checkout_sha(ROOT))
    if args.ref == SELF:
        old = Tree("old", ROOT, new.sha)
    else:
        sha = resolve_ref(ROOT, args.ref)
        old = Tree("old", ref_worktree(ROOT, sha, ROOT / "build"), sha)
    old_runs, old_wall = run_trail(args.python, old, args, args.old_controller)
    new_runs, new_wall = run_trail(args.python, new, args, args.new_controller)
    rows = pair_runs(old_runs, new_runs)
    policies = summarize_policies(rows, old_runs, new_runs)
    report = {
        "command": [Path(args.python).name, "benchmarks/trail_equivalence.py", *(argv or sys.argv[1:])],
        "bench": f"semloco bench trail --trail {args.trail} --policies {args.policies} "
        f"--repeats {args.repeats} --workers {args.workers} --json",
        "ref": args.ref,
        "ref_sha": old.sha,
        "controllers": {
            "old": args.old_controller and args.old_controller.read_text(),
            "new": args.new_controller and args.new_controller.read_text(),
        },
        "new_sha": new.sha,
        "machine": machine_info(),
        "wall_s": {
            "old": round(old_wall, 1),
            "new": round(new_wall, 1),
            "ratio": round(new_wall / old_wall, 3),
        },
        "policies": policies,
        "runs": rows,
    }
    write_report(args.out, report)
    for r in rows:
        print(
            f"{r['policy']:12s} seed {r['seed']}: {r['time_s']['old']} → {r['time_s']['new']} s "
            f"(ratio {r['time_ratio']}), failures {len(r['failures']['old'])} → {len(r['failures']['new'])}"
        )
    for policy, entry in policies.items():
        t, f = entry["traversal_time_s"], entry["failures"]
        print(
            f"{policy:12s} time {t['old']['mean']} → {t['new']['mean']} s "
            f"(difference {t.get('difference')}), failures {f['old']['failures']} → "
            f"{f['new']['failures']} (p {f['p_value']}), equivalent: {entry['equivalent']}"
        )
    print(f"wall {old_wall:.0f} s → {new_wall:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
