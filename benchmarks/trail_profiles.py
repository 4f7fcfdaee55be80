"""The test trail walked by the realistic and the ideal A1, side by side (issue 14).

    PYTHONPATH=src python benchmarks/trail_profiles.py --a1 runs/i14/trail_a1 \
        --ideal runs/i14/trail_ideal --out docs/results/trail_profiles

Reads the two `semloco bench trail` report folders (``trail.json``, written by
``semloco bench trail --profile a1|ideal --out DIR``) and writes ``OUT.json`` (both summaries,
the failures of every run by kind and terrain, the commands) and ``OUT.md`` (one table).
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

from semloco.bench.results import TrailReport
from semloco.bench.trail_report import PAPER_TRAIL
from semloco.policies import display_name, policy_info


def causes(report: TrailReport, policy: str) -> dict[str, int]:
    """Failures of ``policy``'s runs, counted by ``kind:terrain``."""
    return dict(
        Counter(f"{f.kind}:{f.terrain}" for r in report.runs if r.policy == policy for f in r.failure_log)
    )


def cell(report: TrailReport, policy: str) -> str:
    row = next((r for r in report.summary if r.policy == policy), None)
    if row is None:
        return "— | —"
    time_txt = f"{row.time_min_mean:.2f}" if row.completed == row.runs else f"∞ ({row.completed}/{row.runs})"
    per_run = ", ".join(str(r.failures) for r in report.runs if r.policy == policy)
    return f"{time_txt} | {per_run}"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--a1", type=Path, required=True)
    p.add_argument("--ideal", type=Path, required=True)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    reports = {
        name: TrailReport.from_json(json.loads((folder / "trail.json").read_text()))
        for name, folder in (("a1", args.a1), ("ideal", args.ideal))
    }
    policies = list(dict.fromkeys(r.policy for rep in reports.values() for r in rep.summary))
    lines = [
        "| policy | a1: time (min) | a1: failures per seed | ideal: time (min) | ideal: failures per seed "
        "| paper time (min) | paper failures |",
        "|---|---|---|---|---|---|---|",
    ]
    for policy in policies:
        paper = PAPER_TRAIL.get(policy_info(policy).paper_key)
        pt = "—" if paper is None else ("∞" if paper[0] is None else f"{paper[0]:g}")
        pf = "—" if paper is None else str(paper[1])
        lines.append(
            f"| {display_name(policy)} | {cell(reports['a1'], policy)} | {cell(reports['ideal'], policy)} "
            f"| {pt} | {pf} |"
        )
    doc = {
        "command": f"PYTHONPATH=src python benchmarks/trail_profiles.py --a1 {args.a1} --ideal {args.ideal} "
        f"--out {args.out}",
        "made_from": {
            name: f"semloco bench trail --trail {rep.trail} --policies ... --repeats {rep.repeats} "
            f"--workers 1 --profile {name} --out {folder}"
            for (name, rep), folder in zip(reports.items(), (args.a1, args.ideal), strict=True)
        },
        "repeats": {name: rep.repeats for name, rep in reports.items()},
        "summary": {name: [s.to_json() for s in rep.summary] for name, rep in reports.items()},
        "failure_causes": {name: {p: causes(rep, p) for p in policies} for name, rep in reports.items()},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(doc, indent=1) + "\n")
    args.out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
