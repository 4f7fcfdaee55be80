"""The learning commands: demonstrations, segmentation pre-training, behaviour cloning.

semloco collect --trails T [T ...] --frames N --demonstrator scripted|teleop|gamepad --out DIR
semloco teleop --trail T --out DIR [--frames N] [--gamepad]
semloco data info DIR [--json]
semloco data show DIR --out PNG [--count N]          (and an SVG beside the PNG)
semloco checkpoint convert OLD NEW --trust           (a checkpoint that needs pickle, as plain data)
semloco offroad-sim --out DIR [--recipe TOML] [--scenes N] [--views N] [--seed K] [--looks L]
semloco pretrain [--data DIR] --out CKPT [--recipe TOML] [--epochs N] [--batch-size N] [--lr LR]
                 [--seed K] [--device auto|cpu|cuda] [--resume] [--export PATH]
semloco train --demos DIR --embedding hidden|class-label|scratch --epochs 60 --batch-size 32
              --lr 1e-3 --seed K --out CKPT [--val-demos DIR] [--segmentation CKPT] [--resume]
semloco speedmap --policy CKPT [CKPT ...] --demos DIR --out PNG [--count N]  (and an SVG beside it)

``train`` and ``pretrain`` also draw their training curves beside the checkpoint, from the log
they write there: ``NAME.pt`` → ``NAME.log.jsonl`` → ``NAME_curves.png`` / ``.svg``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from semloco.cli.args import add_looks_option, add_profile_option, image_size, positive_float, positive_int
from semloco.envs.looks import LOOKS


# --- collect / teleop ---------------------------------------------------------------------------
def add_collect(sub) -> None:
    """Add ``semloco collect`` and ``semloco teleop``."""
    p = sub.add_parser("collect", help="record demonstrations (camera frames + speed commands)")
    p.add_argument("--trails", nargs="+", required=True, help="trail names, terrain names or TOML paths")
    p.add_argument("--frames", type=positive_int("--frames"), required=True, help="frames to hold in --out")
    p.add_argument("--demonstrator", choices=("scripted", "teleop", "gamepad"), default="scripted")
    p.add_argument("--out", type=Path, required=True, help="demonstration folder (resumed if it exists)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--image-size", type=image_size, default=(424, 240), help="WxH (default 424x240)")
    p.add_argument("--no-labels", action="store_true", help="skip the segmentation render")
    p.add_argument("--chunk-frames", type=positive_int("--chunk-frames"), default=200)
    p.add_argument("--no-progress", action="store_true")
    add_profile_option(p)
    add_looks_option(p)
    p.set_defaults(run=_run_collect)
    t = sub.add_parser("teleop", help="drive the simulated A1 yourself and record it (needs a display)")
    t.add_argument("--trail", default="mixed_train_a")
    t.add_argument("--out", type=Path, required=True)
    t.add_argument("--frames", type=positive_int("--frames"), default=7239)
    t.add_argument("--gamepad", action="store_true", help="use a gamepad (pip install 'semloco[teleop]')")
    t.add_argument("--seed", type=int, default=0)
    t.set_defaults(run=_run_teleop)


def _run_collect(args) -> int:
    if args.demonstrator != "scripted":
        from semloco.demos.teleop import use_display

        use_display()
    from semloco.demos.collect import collect

    result = collect(
        args.out,
        args.trails,
        args.frames,
        demonstrator=args.demonstrator,
        seed=args.seed,
        image_size=args.image_size,
        labels=not args.no_labels,
        chunk_frames=args.chunk_frames,
        progress=not args.no_progress,
        profile=args.profile,
        looks=args.looks,
    )
    print(json.dumps(result))
    return 0


def _run_teleop(args) -> int:
    from semloco.demos.teleop import use_display

    use_display()
    from semloco.demos.collect import collect

    result = collect(args.out, [args.trail], args.frames, "gamepad" if args.gamepad else "teleop", args.seed)
    print(json.dumps(result))
    return 0


# --- data ----------------------------------------------------------------------------------------
def add_data(sub) -> None:
    """Add ``semloco data info`` and ``semloco data show``."""
    p = sub.add_parser("data", help="inspect a demonstration folder")
    d = p.add_subparsers(dest="data", required=True)
    info = d.add_parser("info", help="frames, walks, terrain mix, speed histogram")
    info.add_argument("dir", type=Path)
    info.add_argument("--json", action="store_true")
    info.set_defaults(run=_run_data_info)
    show = d.add_parser("show", help="a figure of frames with their speed commands")
    show.add_argument("dir", type=Path)
    show.add_argument("--out", type=Path, required=True, help="PNG to write (and an SVG beside it)")
    show.add_argument("--count", type=positive_int("--count"), default=16, help="frames (evenly spread)")
    show.set_defaults(run=_run_data_show)


def _run_data_info(args) -> int:
    from semloco.demos import dataset_info

    info = dataset_info(args.dir)
    if args.json:
        print(json.dumps(info))
        return 0
    print(
        f"{info['path']}: {info['frames']} frames ({info['duration_s']} s) in {info['walks']} walks, "
        f"{info['chunks']} chunks, images {info['image_size'][0]}x{info['image_size'][1]}"
    )
    print(f"trails: {', '.join(info['trails'])}; mean speed {info['speed_mean_mps']:.3f} m/s")
    print("terrain ahead    frames  mean speed (m/s)")
    for name, n in info["terrain_mix"].items():
        print(f"  {name:<14s} {n:6d}  {info['speed_by_terrain_mps'][name]:.3f}")
    print("speed histogram (m/s):")
    top = max(info["speed_histogram"].values()) or 1
    for rng, n in info["speed_histogram"].items():
        print(f"  {rng:>10s} {n:6d} {'#' * round(40 * n / top)}")
    return 0


def _run_data_show(args) -> int:
    from semloco.bench.figures import demonstrations_figure, save_figure
    from semloco.demos import DemoDataset

    if args.out.suffix.lower() != ".png":
        raise ValueError(f"--out must be a .png file, got {args.out}")
    frames = DemoDataset(args.dir).sample(args.count)
    png, svg = save_figure(demonstrations_figure(frames["image"], frames["speed_cmd_mps"]), args.out)
    print(f"wrote {png} and {svg} ({len(frames['image'])} frames)")
    return 0


def add_checkpoint(sub) -> None:
    """Add ``semloco checkpoint convert``."""
    p = sub.add_parser("checkpoint", help="checkpoint files: convert one that needs pickle")
    c = p.add_subparsers(dest="checkpoint", required=True)
    conv = c.add_parser(
        "convert",
        help="rewrite an older checkpoint that needs pickle as tensors and plain data (safe to load)",
    )
    conv.add_argument("old", type=Path)
    conv.add_argument("new", type=Path)
    conv.add_argument(
        "--trust",
        action="store_true",
        help="required: loading OLD unpickles it, which runs any code it carries; only for a file you trust",
    )
    conv.set_defaults(run=_run_checkpoint_convert)


def _run_checkpoint_convert(args) -> int:
    from semloco.perception.checkpoint import convert_checkpoint

    path = convert_checkpoint(args.old, args.new, trust=args.trust)
    print(f"wrote {path} (plain data: loads without pickle)")
    return 0


# --- segmentation -------------------------------------------------------------------------------
def add_pretrain(sub) -> None:
    """Add ``semloco offroad-sim`` and ``semloco pretrain``."""
    o = sub.add_parser("offroad-sim", help="render the simulated off-road driving dataset (RUGD layout)")
    o.add_argument("--out", type=Path, required=True)
    o.add_argument("--recipe", type=Path, default=None, help="recipe TOML (default train/pretrain_cpu.toml)")
    o.add_argument("--scenes", type=positive_int("--scenes"), default=None)
    o.add_argument("--views", type=positive_int("--views"), default=None, help="views per scene")
    o.add_argument("--seed", type=int, default=0)
    o.add_argument(
        "--looks",
        choices=LOOKS,
        default=None,
        help="range of looks each scene draws its light, sky, haze, ground moods and camera from "
        "(default: the recipe's; the shipped recipes draw 'train'; 'heldout' for a scoring set)",
    )
    o.add_argument("--no-progress", action="store_true")
    o.set_defaults(run=_run_offroad_sim)
    p = sub.add_parser("pretrain", help="pre-train FCHarDNet-70 segmentation on a RUGD-layout folder")
    p.add_argument(
        "--data",
        type=Path,
        default=None,
        help="RUGD-layout folder (default: generate the recipe's simulated dataset next to --out)",
    )
    p.add_argument("--out", type=Path, required=True, help="checkpoint to write (resumable)")
    p.add_argument("--recipe", type=Path, default=None, help="recipe TOML (default train/pretrain_cpu.toml)")
    p.add_argument("--epochs", type=positive_int("--epochs"), default=None)
    p.add_argument("--batch-size", type=positive_int("--batch-size"), default=None)
    p.add_argument("--lr", type=positive_float("--lr"), default=None)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--device", default="auto", help="auto, cpu or cuda")
    p.add_argument("--resume", action="store_true", help="continue --out from its last epoch")
    p.add_argument("--export", type=Path, default=None, help="also write a weights-only float16 copy here")
    p.add_argument("--tensorboard", type=Path, default=None, help="also log TensorBoard scalars here")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(run=_run_pretrain)


def _recipe(path: Path | None):
    from semloco.resources import data_path
    from semloco.training.pretrain_segmentation import load_recipe

    return load_recipe(path or data_path("train") / "pretrain_cpu.toml")


def _run_offroad_sim(args) -> int:
    import dataclasses

    from semloco.segmentation.offroad_sim import generate_offroad_dataset

    sim, _ = _recipe(args.recipe)
    changes = {
        k: v
        for k, v in (("scenes", args.scenes), ("views_per_scene", args.views), ("looks", args.looks))
        if v is not None
    }
    result = generate_offroad_dataset(
        args.out, dataclasses.replace(sim, **changes), seed=args.seed, progress=not args.no_progress
    )
    print(json.dumps(result))
    return 0


def _run_pretrain(args) -> int:
    import dataclasses

    from semloco.segmentation.offroad_sim import generate_offroad_dataset
    from semloco.training.pretrain_segmentation import export_segmentation, pretrain

    sim, cfg = _recipe(args.recipe)
    changes = {
        k: v
        for k, v in (
            ("epochs", args.epochs),
            ("batch_size", args.batch_size),
            ("lr", args.lr),
            ("seed", args.seed),
        )
        if v is not None
    }
    cfg = dataclasses.replace(cfg, **changes)
    data = args.data
    if data is None:
        data = args.out.parent / f"{args.out.stem}_offroad_sim"
        print(f"generating the simulated off-road dataset in {data}", file=sys.stderr)
        generate_offroad_dataset(data, sim, seed=cfg.seed, progress=not args.no_progress)
    result = pretrain(
        data,
        args.out,
        cfg,
        device=args.device,
        resume=args.resume,
        progress=not args.no_progress,
        tensorboard_dir=args.tensorboard,
    )
    if args.export:
        export_segmentation(args.out, args.export)
        result["exported"] = str(args.export)
    _training_curves(args.out)
    print(json.dumps(result))
    return 0


# --- behaviour cloning --------------------------------------------------------------------------
def add_train(sub) -> None:
    """Add ``semloco train``."""
    p = sub.add_parser("train", help="behaviour-clone the speed policy from demonstrations")
    p.add_argument("--demos", type=Path, required=True, help="training demonstration folder")
    p.add_argument("--embedding", choices=("hidden", "class-label", "scratch"), default="hidden")
    p.add_argument("--epochs", type=positive_int("--epochs"), default=60)
    p.add_argument("--batch-size", type=positive_int("--batch-size"), default=32)
    p.add_argument("--lr", type=positive_float("--lr"), default=1e-3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="speed-policy checkpoint to write")
    p.add_argument("--val-demos", type=Path, default=None, help="validation folder (another trail)")
    p.add_argument(
        "--segmentation",
        type=Path,
        default=None,
        help="pre-trained segmentation checkpoint (default: the one shipped for the demos' looks)",
    )
    p.add_argument("--max-frames", type=positive_int("--max-frames"), default=None)
    p.add_argument("--scratch-input-scale", type=positive_float("--scratch-input-scale"), default=1.0)
    p.add_argument(
        "--scratch-crop-top", type=float, default=0.0, help="scratch: drop this top fraction of rows"
    )
    p.add_argument("--cache-dir", type=Path, default=None, help="embedding cache (default DEMOS/cache)")
    p.add_argument("--tensorboard", type=Path, default=None, help="also log TensorBoard scalars here")
    p.add_argument("--device", default="auto", help="auto, cpu or cuda")
    p.add_argument("--resume", action="store_true")
    p.add_argument("--json", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(run=_run_train)


def _run_train(args) -> int:
    from semloco.demos import DemoDataset
    from semloco.demos.collect import writer_looks
    from semloco.perception.checkpoint import load_checkpoint
    from semloco.resources import default_segmentation_checkpoint
    from semloco.training.bc import TrainConfig, train_speed_policy

    DemoDataset(args.demos)  # a bad folder fails before any work
    if args.val_demos:
        DemoDataset(args.val_demos)
    seg = None
    if args.embedding != "scratch":
        seg = args.segmentation or default_segmentation_checkpoint(writer_looks(args.demos))
        load_checkpoint(seg, "segmentation")
    if not 0.0 <= args.scratch_crop_top < 0.75:
        raise ValueError(f"--scratch-crop-top must be within [0, 0.75), got {args.scratch_crop_top}")
    cfg = TrainConfig(
        embedding=args.embedding,
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        seed=args.seed,
        scratch_input_scale=args.scratch_input_scale,
        scratch_crop_top_frac=args.scratch_crop_top,
        max_frames=args.max_frames,
    )
    result = train_speed_policy(
        args.demos,
        args.out,
        cfg,
        val_demos=args.val_demos,
        segmentation=seg,
        device=args.device,
        resume=args.resume,
        progress=not args.no_progress,
        cache_dir=args.cache_dir,
        tensorboard_dir=args.tensorboard,
    )
    png, _ = _training_curves(args.out)
    print(
        json.dumps(result)
        if args.json
        else f"{result['embedding']}: train MSE {result['train_mse']:.4f}, val MSE {result['val_mse']} "
        f"({result['frames']} frames, {result['seconds']} s) → {result['out']}; curves {png}"
    )
    return 0


def _training_curves(checkpoint: Path) -> list[Path]:
    """The training curves (PNG, SVG) beside the checkpoint, from the log training wrote there."""
    from semloco.bench.redraw import write_training_curves

    return write_training_curves(checkpoint.with_suffix(".log.jsonl"))


def add_speedmap(sub) -> None:
    """Add ``semloco speedmap``."""
    p = sub.add_parser(
        "speedmap", help="speed maps of one or more policies over demonstration frames (PNG and SVG)"
    )
    p.add_argument("--policy", type=Path, nargs="+", required=True, help="speed-policy checkpoints (columns)")
    p.add_argument("--demos", type=Path, required=True)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--count", type=positive_int("--count"), default=4, help="frames (rows), evenly spread")
    p.add_argument(
        "--downscale", type=positive_int("--downscale"), default=1, help="keep every k-th pixel of the frames"
    )
    p.add_argument(
        "--labels",
        nargs="+",
        default=None,
        help="column titles, one per --policy (default: their embeddings)",
    )
    p.set_defaults(run=_run_speedmap)


def _run_speedmap(args) -> int:
    import numpy as np

    from semloco.bench.figures import SpeedMapColumn, save_figure, speed_map_figure
    from semloco.demos import DemoDataset
    from semloco.perception.policy import SpeedPolicy

    if args.out.suffix.lower() != ".png":
        raise ValueError(f"--out must be a .png file, got {args.out}")
    if args.labels is not None and len(args.labels) != len(args.policy):
        raise ValueError(
            f"--labels needs one title per --policy ({len(args.policy)}), got {len(args.labels)}"
        )
    policies = [SpeedPolicy.from_checkpoint(p) for p in args.policy]
    titles = args.labels or [pol.embedding for pol in policies]
    data = DemoDataset(args.demos).sample(args.count)
    images = data["image"]
    columns = [
        SpeedMapColumn(
            title,
            np.stack([pol.speed_map(img) for img in images]),
            np.array([pol(img) for img in images]),
            pol.crop_top_frac,
        )
        for title, pol in zip(titles, policies, strict=True)
    ]
    k = args.downscale  # the frames only: the maps are drawn over them at any size
    fig = speed_map_figure(images[:, ::k, ::k], columns, commands_mps=data["speed_cmd_mps"])
    png, svg = save_figure(fig, args.out)
    print(f"wrote {png} and {svg}: columns = frame (demonstrator's command), " + ", ".join(titles))
    return 0
