"""The perception benchmarks: terrain looks, a speed policy, the ablation, perception cost.

semloco bench looks [--renders N] [--train-seeds N] [--test-seeds N] [--json]
semloco bench policy --policy CKPT --demos DIR [--closed-loop [--trail NAME] [--seed K]] [--json]
semloco bench ablation [--seeds 5] [--work DIR] [--paper-size] [--json] (see `semloco.bench.ablation`)
semloco bench perception [--segmentation CKPT] [--demos DIR] [--epochs N] [--frames N] [--json]
semloco bench segmentation --segmentation CKPT [CKPT ...] [--rugd DIR ...] [--demos DIR ...] [--out JSON]
"""

from __future__ import annotations

import json
from pathlib import Path

from semloco.cli.args import add_looks_option, add_profile_option, positive_int
from semloco.envs.looks import LOOKS


def add_looks(bench) -> None:
    """Add ``semloco bench looks``."""
    lk = bench.add_parser("looks", help="terrain classifier on camera crops, tested on unseen terrain seeds")
    lk.add_argument("--renders", type=int, default=200, help="renders per class (train + test)")
    lk.add_argument("--train-seeds", type=int, default=4)
    lk.add_argument("--test-seeds", type=int, default=2)
    lk.add_argument(
        "--looks",
        choices=LOOKS,
        default="plain",
        help="plain: train and test on the plain look; train: on the training range of looks; "
        "heldout: train on the training range, test on it and on the held-out range",
    )
    lk.add_argument("--out", type=Path, default=None, help="also write the report JSON here")
    lk.add_argument("--json", action="store_true")
    lk.set_defaults(run=_run_looks)


def _run_looks(args) -> int:
    from semloco.bench.looks import run_looks

    if args.renders < args.train_seeds + args.test_seeds:
        raise ValueError("--renders must be at least one per seed")
    report = run_looks(args.renders, args.train_seeds, args.test_seeds, looks=args.looks)
    if args.out is not None:
        from semloco.bench.report import write_json

        args.out.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.out, report)
    if args.json:
        print(json.dumps(report))
        return 0
    print(
        f"trained on the {report['trained_on_looks']} looks ({report['train_renders']} renders), "
        f"{report['test_renders']} test renders per range of looks, unseen terrain seeds"
    )
    by_class = report["per_class_accuracy_by_looks"]
    print(f"  {'':>12s}  " + "  ".join(f"{k:>8s}" for k in by_class))
    print(f"  {'accuracy':>12s}  " + "  ".join(f"{v:8.1%}" for v in report["accuracy_by_looks"].values()))
    for name in report["classes"]:
        print(f"  {name:>12s}  " + "  ".join(f"{by_class[k][name]:8.1%}" for k in by_class))
    return 0


def add_policy(bench) -> None:
    """Add ``semloco bench policy``."""
    p = bench.add_parser("policy", help="a speed policy on a demonstration folder: per-segment R², MSE")
    p.add_argument("--policy", type=Path, required=True)
    p.add_argument("--demos", type=Path, required=True)
    p.add_argument(
        "--closed-loop",
        action="store_true",
        help="walk the demonstrations' trail with the policy in the loop instead of replaying frames",
    )
    p.add_argument("--trail", default=None, help="closed loop: another trail than the demonstrations'")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    add_profile_option(p)
    add_looks_option(p)  # closed loop: the camera's range of looks on the walk
    p.set_defaults(run=_run_policy)


def add_ablation(bench) -> None:
    """Add ``semloco bench ablation``."""
    p = bench.add_parser("ablation", help="perception ablation: hidden vs class-label vs scratch embedding")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument(
        "--work", type=Path, default=Path("runs/ablation"), help="folder for data, checkpoints, report"
    )
    p.add_argument(
        "--demos", type=Path, default=None, help="training demonstrations (default: record into --work)"
    )
    p.add_argument("--val-demos", type=Path, default=None, help="validation demonstrations (another trail)")
    p.add_argument(
        "--segmentation", type=Path, default=None, help="segmentation checkpoint (default: shipped)"
    )
    p.add_argument("--embeddings", nargs="+", default=["hidden", "class-label", "scratch"])
    p.add_argument("--train-frames", type=int, default=7239)
    p.add_argument("--val-frames", type=int, default=700)
    p.add_argument("--epochs", type=int, default=60)
    p.add_argument("--scratch-epochs", type=int, default=15)
    p.add_argument("--scratch-frames", type=int, default=1200)
    p.add_argument("--scratch-input-scale", type=float, default=0.5)
    p.add_argument("--scratch-crop-top", type=float, default=0.5)
    p.add_argument(
        "--paper-size",
        action="store_true",
        help="scratch as the paper: all frames, 60 epochs, the whole image at full size (GPU)",
    )
    p.add_argument("--device", default="auto")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_run_ablation)


def _run_ablation(args) -> int:
    from semloco.bench.ablation import format_ablation, run_ablation

    if args.paper_size:
        args.scratch_epochs, args.scratch_frames = args.epochs, None
        args.scratch_input_scale, args.scratch_crop_top = 1.0, 0.0
    report = run_ablation(
        args.seeds,
        args.work,
        args.demos,
        args.val_demos,
        args.segmentation,
        tuple(args.embeddings),
        args.train_frames,
        args.val_frames,
        args.epochs,
        args.scratch_epochs,
        args.scratch_frames,
        args.scratch_input_scale,
        args.scratch_crop_top,
        args.device,
        progress=not args.json,
    )
    print(json.dumps(report) if args.json else format_ablation(report))
    return 0


def add_perception(bench) -> None:
    """Add ``semloco bench perception``."""
    pp = bench.add_parser(
        "perception", help="speed-policy frame rate; behaviour-cloning time and peak memory"
    )
    pp.add_argument("--segmentation", type=Path, default=None, help="checkpoint (default: shipped)")
    pp.add_argument("--demos", type=Path, default=None, help="time behaviour cloning on this folder")
    pp.add_argument("--epochs", type=positive_int("--epochs"), default=60)
    pp.add_argument("--frames", type=positive_int("--frames"), default=30, help="frames timed")
    pp.add_argument("--json", action="store_true")
    pp.set_defaults(run=_run_perception)


def _run_perception(args) -> int:
    from semloco.bench.perception_perf import run_perception_perf
    from semloco.resources import default_segmentation_checkpoint

    seg = args.segmentation or default_segmentation_checkpoint()
    report = run_perception_perf(seg, args.demos, args.epochs, args.frames)
    if args.json:
        print(json.dumps(report))
        return 0
    p = report["policy"]
    print(
        f"speed policy at {p['image_size'][0]}x{p['image_size'][1]}: {p['frame_ms_median']} ms/frame "
        f"({p['fps']} frames/s, {p['threads']} threads)"
    )
    if "bc" in report:
        b = report["bc"]
        print(
            f"behaviour cloning, {b['frames']} frames x {b['epochs']} epochs: "
            f"{b['train_s_with_cached_embeddings']} s with cached embeddings "
            f"(cache built in {b['cache_build_s']} s), peak memory {b['peak_rss_gb']} GB"
        )
    return 0


def add_segmentation(bench) -> None:
    """Add ``semloco bench segmentation``."""
    p = bench.add_parser(
        "segmentation", help="segmentation checkpoints' mIoU on RUGD-layout folders and labelled demos"
    )
    p.add_argument(
        "--segmentation", type=Path, nargs="+", default=None, help="checkpoints (default: every shipped one)"
    )
    p.add_argument("--rugd", type=Path, nargs="*", default=[], help="RUGD-layout folders (offroad-sim, RUGD)")
    p.add_argument(
        "--split", choices=("train", "val", "test", "all"), default="val", help="split of each --rugd folder"
    )
    p.add_argument("--demos", type=Path, nargs="*", default=[], help="demonstration folders with labels")
    p.add_argument("--frames", type=positive_int("--frames"), default=400, help="frames per --demos folder")
    p.add_argument("--device", default="auto")
    p.add_argument("--out", type=Path, default=None, help="also write the report JSON here")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_run_segmentation)


def _run_segmentation(args) -> int:
    from semloco.bench.report import write_json
    from semloco.bench.segmentation_eval import demos_set, format_scores, rugd_set, score_segmentation
    from semloco.resources import SEGMENTATION_CHECKPOINTS, default_segmentation_checkpoint

    if not args.rugd and not args.demos:
        raise ValueError("bench segmentation: name at least one scoring set (--rugd DIR or --demos DIR)")
    sets = [rugd_set(r, args.split) for r in args.rugd] + [demos_set(d, args.frames) for d in args.demos]
    checkpoints = args.segmentation or [default_segmentation_checkpoint(k) for k in SEGMENTATION_CHECKPOINTS]
    report = score_segmentation(checkpoints, sets, args.device)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.out, report)
    print(json.dumps(report) if args.json else format_scores(report))
    return 0


def _run_policy(args) -> int:
    from semloco.bench.policy_eval import closed_loop_r2
    from semloco.demos import DemoDataset
    from semloco.perception.policy import SpeedPolicy
    from semloco.training.evaluation import segment_r2

    policy = SpeedPolicy.from_checkpoint(args.policy)
    DemoDataset(args.demos)
    if args.closed_loop:
        result = closed_loop_r2(
            policy, args.demos, args.trail, args.seed, progress=not args.json, profile=args.profile,
            looks=args.looks,
        )  # fmt: skip
    else:
        result = segment_r2(policy, args.demos, progress=not args.json)
    if args.json:
        print(json.dumps(result.to_json() if args.closed_loop else result))
        return 0
    if args.closed_loop:
        print(
            f"closed loop on {result.trail}: per-segment R² = {result.r2:.3f}, "
            f"{result.failures} failures, {result.time_s} s"
        )
        for s in result.segments:
            print(
                f"  {s.segment:3d} {s.terrain:<14s} demonstrator {s.demonstrator_mps:.3f}  "
                f"policy {s.policy_mps:.3f} m/s"
            )
        return 0
    print(f"per-segment R² = {result['r2']:.3f}")
    print("walk seg terrain        frames  demonstrator  policy (m/s)")
    for s in result["segments"]:
        print(
            f"{s['walk']:4d} {s['segment']:3d} {s['terrain']:<14s} {s['frames']:6d}  "
            f"{s['demonstrator_mps']:.3f}"
            f"         {s['policy_mps']:.3f}"
        )
    return 0
