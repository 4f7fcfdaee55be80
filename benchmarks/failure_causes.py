"""Root causes of failures, counted per speed, from `semloco bench explain` reports side by side.

Run it from the repository with the project's venv python::

    python benchmarks/failure_causes.py NAME=EXPLAIN_JSON [NAME=EXPLAIN_JSON ...] --out DIR

Each ``explain.json`` (`semloco.bench.explain.ExplainReport`) comes from the runs of one
setting (e.g. the feet on the height field, then on plates). The script counts every failure's
root cause by the speed in its run's slug, and how many failures had the height field holding
a foot (`held_by_ground`) anywhere in their last 2 s, whatever the root cause; it writes
``DIR/causes.json`` (with this command) and a bar figure ``DIR/causes.png`` / ``.svg``.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections import Counter, defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def count(report: dict) -> dict:
    """Root causes per speed and the failures with a held foot, from one explain report."""
    causes: dict[str, Counter] = defaultdict(Counter)
    held: Counter = Counter()
    for failure in report["failures"]:
        match = re.search(r"-([0-9.]+)mps", failure["source"])
        speed = match.group(1) if match else "?"
        causes[speed][failure["cause"]] += 1
        held[speed] += any(hit["rule"] == "held_by_ground" for hit in failure["hits"])
    speeds = sorted(causes, key=float)
    return {
        "root_causes": {s: dict(causes[s].most_common()) for s in speeds},
        "failures": {s: sum(causes[s].values()) for s in speeds},
        "with_a_held_foot": {s: held[s] for s in speeds},
    }


def figure(counts: dict[str, dict], out: Path) -> None:
    """One bar group per root cause, a bar per setting (all speeds together)."""
    totals = {name: Counter() for name in counts}
    for name, c in counts.items():
        for per_speed in c["root_causes"].values():
            totals[name].update(per_speed)
    kinds = sorted(set().union(*totals.values()), key=lambda k: -sum(t[k] for t in totals.values()))
    fig, ax = plt.subplots(figsize=(8, 3.6), layout="constrained")
    width = 0.8 / len(totals)
    for i, (name, total) in enumerate(totals.items()):
        ax.bar([k + i * width for k in range(len(kinds))], [total[k] for k in kinds], width, label=name)
    ax.set_xticks([k + 0.4 - width / 2 for k in range(len(kinds))], [k.replace("_", " ") for k in kinds])
    ax.tick_params(axis="x", labelrotation=30)
    ax.set_ylabel("failures (root cause)")
    ax.legend(frameon=False)
    for ext in ("png", "svg"):
        fig.savefig(out / f"causes.{ext}", dpi=120)
    plt.close(fig)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("reports", nargs="+", help="NAME=EXPLAIN_JSON")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    counts = {}
    for spec in args.reports:
        name, sep, path = spec.partition("=")
        if not sep:
            p.error(f"expected NAME=EXPLAIN_JSON, got {spec!r}")
        counts[name] = {"explain": path, **count(json.loads(Path(path).read_text()))}
    args.out.mkdir(parents=True, exist_ok=True)
    command = "python benchmarks/failure_causes.py " + " ".join(args.reports) + f" --out {args.out}"
    (args.out / "causes.json").write_text(
        json.dumps({"command": command, "settings": counts}, indent=2) + "\n"
    )
    figure(counts, args.out)
    print(json.dumps(counts, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
