"""The whole-pipeline jobs: ``semloco demo`` (laptop size) and ``semloco reproduce`` (paper size).

semloco demo [--out DIR] [--frames N] [--val-frames N] [--trail NAME] [--epochs N] [--seed K]
             [--video-steps N] [--no-video] [--quick]
semloco reproduce [--out DIR] [--rugd DIR] [--segmentation CKPT] [--device D] [--workers N]
                  [--repeats N] [--seeds N] [--scratch-size paper|cpu]
"""

from __future__ import annotations

import json
from pathlib import Path

from semloco.cli.args import positive_int


def add_demo(sub) -> None:
    """Add ``semloco demo``."""
    p = sub.add_parser(
        "demo", help="the whole pipeline at laptop size: record, train, walk, report (a few minutes)"
    )
    p.add_argument(
        "--out", type=Path, default=Path("reports/demo"), help="report folder (resumed if present)"
    )
    from semloco.demo import DEFAULT

    p.add_argument(
        "--frames", type=positive_int("--frames"), default=DEFAULT["frames"], help="demonstration frames"
    )
    p.add_argument("--val-frames", type=positive_int("--val-frames"), default=DEFAULT["val_frames"])
    p.add_argument("--trail", default=DEFAULT["trail"], help="trail the three policies walk")
    p.add_argument("--epochs", type=positive_int("--epochs"), default=DEFAULT["epochs"])
    p.add_argument(
        "--video-steps",
        type=positive_int("--video-steps"),
        default=DEFAULT["video_steps"],
        help="skill periods the video shows (%(default)s; 0.33 s each)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-video", action="store_true", help="skip the MP4")
    p.add_argument(
        "--quick",
        action="store_true",
        help="every stage at smoke size (semloco.demo.QUICK: 30 + 15 frames, 2 epochs, 5 s walks of "
        "the grass course, a 3-step video): checks an install, its numbers mean nothing",
    )
    p.set_defaults(run=_run_demo)


def _run_demo(args) -> int:
    from semloco.demo import QUICK, run_demo

    size = dict(QUICK) if args.quick else {
        "frames": args.frames, "val_frames": args.val_frames, "trail": args.trail, "epochs": args.epochs,
        "video_steps": args.video_steps,
    }  # fmt: skip
    run_demo(args.out, seed=args.seed, video=not args.no_video, **size)
    return 0


def add_reproduce(sub) -> None:
    """Add ``semloco reproduce``."""
    p = sub.add_parser("reproduce", help="the paper-size pipeline: pre-train, record, ablation, trail, sweep")
    p.add_argument("--out", type=Path, default=Path("runs/reproduce"), help="folder (every stage resumes)")
    p.add_argument("--rugd", type=Path, default=None, help="RUGD on disk (default: the simulated dataset)")
    p.add_argument("--segmentation", type=Path, default=None, help="skip pre-training: use this checkpoint")
    p.add_argument("--device", default="auto")
    p.add_argument("--workers", type=positive_int("--workers"), default=1)
    p.add_argument("--repeats", type=positive_int("--repeats"), default=3, help="trail runs per policy")
    p.add_argument("--seeds", type=positive_int("--seeds"), default=5, help="ablation seeds")
    p.add_argument(
        "--scratch-size",
        choices=("paper", "cpu"),
        default="paper",
        help="the ablation's from-scratch network: the paper's size (a GPU job) or the CPU size",
    )
    p.set_defaults(run=_run_reproduce)


def _run_reproduce(args) -> int:
    from semloco.reproduce import run_reproduce

    if args.rugd is not None:
        from semloco.segmentation.rugd import RugdDataset

        RugdDataset(args.rugd, "train")  # a wrong folder fails before hours of work
    if args.segmentation is not None:
        from semloco.perception.checkpoint import load_checkpoint

        load_checkpoint(args.segmentation, "segmentation")
    summary = run_reproduce(
        args.out,
        args.rugd,
        args.device,
        args.workers,
        args.repeats,
        args.seeds,
        args.segmentation,
        args.scratch_size,
    )
    print(json.dumps(summary, indent=2))
    return 0
