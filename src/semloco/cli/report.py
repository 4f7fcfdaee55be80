"""``semloco report redraw DIR``: every figure of a results folder, redrawn from its stored JSON.
``semloco report compare A B``: two trail results side by side, if they may be compared.
``semloco report leaderboard DIR… --out FILE``: the leaderboard page from stored suite results.

See `semloco.bench.redraw` for which files give which figures; ``make results`` runs it on
``docs/results``. See `semloco.bench.compare` for when two results are comparable and which
tests tell whether two policies differ.
"""

from __future__ import annotations

import json
from pathlib import Path


def add_report(sub) -> None:
    """Add ``semloco report redraw``."""
    report = sub.add_parser("report", help="report folders: redraw their figures from the stored results")
    actions = report.add_subparsers(dest="action", required=True)
    redraw = actions.add_parser("redraw", help="redraw every figure (PNG + SVG) of DIR from its JSON")
    redraw.add_argument("dir", type=Path, help="a results folder (searched with its sub-folders)")
    redraw.add_argument("--json", action="store_true", help="print the written files as a JSON list")
    redraw.set_defaults(run=_run_redraw)
    compare = actions.add_parser(
        "compare",
        help="two trail or suite results (trail.json, suite.json, their folders) side by side, if comparable",
    )
    compare.add_argument("a", type=Path, help="result A")
    compare.add_argument("b", type=Path, help="result B")
    compare.add_argument(
        "--pair",
        nargs=2,
        action="append",
        metavar=("POLICY_A", "POLICY_B"),
        help="compare POLICY_A of A with POLICY_B of B (repeatable; default: every policy in both, by name)",
    )
    compare.add_argument("--json", action="store_true", help="print the comparison as JSON")
    compare.set_defaults(run=_run_compare)
    board = actions.add_parser("leaderboard", help="the leaderboard page from stored suite results")
    board.add_argument("results", nargs="+", type=Path, help="suite results (suite.json or its folder)")
    board.add_argument("--out", type=Path, required=True, help="the Markdown page to write")
    board.set_defaults(run=_run_leaderboard)


def _run_redraw(args) -> int:
    from semloco.bench.redraw import redraw_results

    written = redraw_results(args.dir)
    if args.json:
        print(json.dumps([str(p) for p in written]))
    else:
        for path in written:
            print(path)
        print(f"{len(written)} figure files written")
    return 0


def _run_compare(args) -> int:
    """Exit status 0 when the results are comparable (the table printed), 1 when not (the
    reasons printed)."""
    import sys

    from semloco.bench.compare import (
        compare_reports,
        comparison_json,
        format_comparison,
        load_result,
        result_comparability,
    )

    a, b = load_result(args.a), load_result(args.b)
    verdict = result_comparability(a, b)
    pairs = [tuple(p) for p in args.pair] if args.pair else None
    rows = ()
    if verdict.comparable:
        shared = [t for t in a.trails if t in b.trails]
        rows = tuple(c for t in shared for c in compare_reports(a.trails[t], b.trails[t], pairs))
    if args.json:
        print(json.dumps(comparison_json(verdict, rows)))
    elif not verdict.comparable:
        print(f"{args.a} and {args.b} are not comparable:", file=sys.stderr)
        for reason in verdict.reasons:
            print(f"  - {reason}", file=sys.stderr)
    elif not rows:
        print("comparable, but no policy is in both; name pairs with --pair POLICY_A POLICY_B")
    else:
        print(format_comparison(rows))
    return 0 if verdict.comparable else 1


def _run_leaderboard(args) -> int:
    from semloco.bench.leaderboard import leaderboard

    page = leaderboard(args.results)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(page)
    print(f"{args.out}: {len(args.results)} suite result(s)")
    return 0
