"""The navigation benchmark: reaching a goal across a field.

semloco bench field --policies P,P,... [--fields NAME ...] [--repeats N] [--workers N | --ray [ADDRESS]]
                    [--out DIR] [--max-failures N] [--json] [--profile P]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from semloco.cli.args import add_looks_option, add_profile_option, policy_list, positive_int


def add_field(bench) -> None:
    """Add ``semloco bench field``."""
    from semloco.bench.field import FIELDS

    p = bench.add_parser(
        "field",
        help="time to goal, failures, path and energy across fields (straight-to-goal, navigator, planner)",
    )
    p.add_argument(
        "--policies",
        required=True,
        help="comma-separated: straight-to-goal:CKPT, navigator:CKPT, field-planner and "
        "planner-route:CKPT (privileged), or any trail policy (it walks straight on)",
    )
    p.add_argument("--fields", nargs="+", default=list(FIELDS), help="field names or TOML paths")
    p.add_argument("--repeats", type=positive_int("--repeats"), default=3, help="seeds per field and policy")
    p.add_argument("--workers", type=positive_int("--workers"), default=1, help="local processes")
    p.add_argument(
        "--out", type=Path, default=Path("runs/field"), help="report folder (runs/ inside: resume)"
    )
    p.add_argument("--max-failures", type=int, default=10, help="failures put back before one ends a run")
    p.add_argument(
        "--ray", nargs="?", const="auto", default=None, metavar="ADDRESS",
        help="run on a Ray cluster (default address: auto; 'local' starts one here)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true")
    add_profile_option(p)
    add_looks_option(p)
    p.set_defaults(run=_run_field)


def _progress(result) -> None:
    reached = f"{result.time_s:.1f} s" if result.reached else "not reached"
    print(
        f"  {result.field} {result.policy} seed {result.seed}: {reached}, {result.failures} failure(s) "
        f"({result.wall_s} s)",
        file=sys.stderr,
        flush=True,
    )


def _run_field(args) -> int:
    from semloco.bench.field import format_field, run_field_bench

    policies = policy_list(args.policies)
    if args.max_failures < 0:
        raise ValueError(f"--max-failures must be ≥ 0, got {args.max_failures}")
    report = run_field_bench(
        policies,
        args.fields,
        args.repeats,
        args.workers,
        args.out,
        None if args.json else _progress,
        max_failures=args.max_failures,
        ray_address=args.ray,
        profile=args.profile,
        inline=False,  # every run in a fresh process, as `semloco.bench.procs` makes it
        looks=args.looks,
    )
    print(
        json.dumps(report.to_json()) if args.json else format_field(report) + f"\nreport: {args.out}/field.md"
    )
    return 0
