"""Fall forensics: why each stored failure happened.

semloco bench explain RUN_DIR [--out DIR] [--video] [--viewer] [--json]
"""

from __future__ import annotations

import json
from pathlib import Path


def add_explain(bench) -> None:
    """Add ``semloco bench explain``."""
    p = bench.add_parser(
        "explain",
        help="every stored failure under a benchmark folder: a timeline figure and its root cause",
        description="Replay every failure record (runs/*.failures.npz) under RUN_DIR and write, per "
        "failure, a timeline figure (PNG and SVG) and its root cause by the documented rule set "
        "(semloco.bench.fall_rules; docs/failures.md), with explain.json and explain.md.",
    )
    p.add_argument("run_dir", type=Path, help="a benchmark's output folder (or one .failures.npz file)")
    p.add_argument("--out", type=Path, default=None, help="where to write (default: RUN_DIR/explain)")
    p.add_argument(
        "--video",
        action="store_true",
        help="also an MP4 of each record from the chase camera (the video extra)",
    )
    p.add_argument(
        "--viewer", action="store_true", help="play each record in MuJoCo's viewer (needs a display)"
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(run=_run_explain)


def _run_explain(args) -> int:
    from semloco.bench.explain import explain_run_dir, format_explain, progress_line

    report = explain_run_dir(
        args.run_dir, args.out, video=args.video, viewer=args.viewer, progress=progress_line
    )
    print(json.dumps(report.to_json()) if args.json else format_explain(report))
    return 0
