"""``semloco bench suite NAME --policies …``: a named, versioned protocol (`semloco.bench.suite`)."""

from __future__ import annotations

import json
from pathlib import Path

from semloco.cli import args as cli_args
from semloco.cli.args import add_looks_option, add_profile_option, policy_list, positive_int


def add_suite(bench) -> None:
    """Add ``semloco bench suite``."""
    from semloco.bench.suite import list_suites

    p = bench.add_parser(
        "suite",
        help=f"a named, versioned protocol of benchmarks (envs/suites: {', '.join(list_suites())})",
    )
    p.add_argument("name", help="a shipped suite's name (paper-v1, fields-v1) or a suite TOML path")
    p.add_argument(
        "--policies", required=True, help="comma-separated specs, as for `bench trail` (module:factory too)"
    )
    p.add_argument("--workers", type=positive_int("--workers"), default=1, help="local processes")
    p.add_argument("--out", type=Path, required=True, help="report folder (a folder per part inside: resume)")
    p.add_argument(
        "--ray", nargs="?", const="auto", default=None, metavar="ADDRESS",
        help="run on a Ray cluster (default address: auto; 'local' starts one here)",
    )  # fmt: skip
    p.add_argument(
        "--parts",
        nargs="+",
        default=None,
        help="run only these of the suite's parts (trail, unseen, sweep, field)",
    )
    p.add_argument(
        "--quick", action="store_true",
        help="the suite's quick form: a small subset (each part's [PART.quick]) that checks a policy runs",
    )  # fmt: skip
    p.add_argument(
        "--against", type=Path, default=None, metavar="RESULT",
        help="a stored suite result (docs/results/suites/paper-v1): where the policies it lacks stand",
    )  # fmt: skip
    p.add_argument("--json", action="store_true")
    add_profile_option(p)
    add_looks_option(p)
    cli_args.add_controller_option(p)
    p.set_defaults(run=_run_suite)


def _run_suite(args) -> int:
    from semloco.bench.suite import run_suite
    from semloco.bench.suite_report import format_suite
    from semloco.bench.trail import progress_line

    data = run_suite(
        args.name,
        policy_list(args.policies),
        args.out,
        workers=args.workers,
        ray_address=args.ray,
        profile=args.profile,
        controller_config=cli_args.controller_from_toml(args.controller),
        progress=None if args.json else progress_line,
        inline=False,  # every run in a fresh process, as `semloco.bench.procs` makes it
        parts=args.parts,
        quick=args.quick,
        looks=args.looks,
    )
    if args.against is None:
        print(json.dumps(data) if args.json else format_suite(data) + f"\nreport: {args.out}/suite.md")
        return 0
    from semloco.bench.compare import comparison_json, format_comparison, standing

    verdict, rows = standing(args.out, args.against)
    if args.json:
        print(
            json.dumps({**data, "against": {"result": str(args.against), **comparison_json(verdict, rows)}})
        )
        return 0
    print(format_suite(data) + f"\nreport: {args.out}/suite.md\n")
    if not verdict.comparable:
        print(f"not comparable with {args.against}: " + "; ".join(verdict.reasons))
    else:
        print(f"Against {args.against}:\n\n" + format_comparison(rows))
    return 0
