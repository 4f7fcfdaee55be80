"""The perception ablation (paper Table "validation MSE, 5 seeds, final epoch").

For each embedding kind (``hidden``, ``class-label``, ``scratch``) and seed, behaviour-clone a
speed policy on the training demonstrations and read its final-epoch MSE on the validation
demonstrations (another trail). Missing demonstration folders are recorded first (scripted
demonstrator); every run is checkpointed, so an interrupted bench resumes where it stopped.

CPU size by default: the frozen kinds train on every frame for 60 epochs (cheap, cached
embeddings); ``scratch`` trains the whole network, which a 2-core CPU can only afford on a
subset of frames, fewer epochs and the bottom half of the image at half resolution
(``--scratch-*``; ``--paper-size`` lifts all of that, for a GPU).
"""

from __future__ import annotations

import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from semloco.bench.report import markdown_table, write_report

if TYPE_CHECKING:
    from semloco.training.bc import TrainConfig

PAPER_VAL_MSE = {"hidden": (0.061, 0.002), "class-label": (0.075, 0.003), "scratch": (0.088, 0.013)}
TRAIN_TRAILS = ("mixed_train_a", "mixed_train_b")
VAL_TRAILS = ("mixed_val",)


@dataclass(frozen=True)
class _Settings:
    """The recipe shared by every run of the ablation (the report's ``settings``)."""

    epochs: int
    scratch_epochs: int
    scratch_frames: int | None
    scratch_input_scale: float
    scratch_crop_top_frac: float

    def train_config(self, embedding: str, seed: int) -> TrainConfig:
        """The `TrainConfig` of one run."""
        from semloco.training.bc import TrainConfig

        scratch = embedding == "scratch"
        return TrainConfig(
            embedding=embedding,
            epochs=self.scratch_epochs if scratch else self.epochs,
            seed=seed,
            scratch_input_scale=self.scratch_input_scale,
            scratch_crop_top_frac=self.scratch_crop_top_frac,
            max_frames=self.scratch_frames if scratch else None,
        )


def run_ablation(
    seeds: int = 5,
    work: Path | str = "runs/ablation",
    demos: Path | str | None = None,
    val_demos: Path | str | None = None,
    segmentation: Path | str | None = None,
    embeddings: tuple[str, ...] = ("hidden", "class-label", "scratch"),
    train_frames: int = 7239,
    val_frames: int = 700,
    epochs: int = 60,
    scratch_epochs: int = 15,
    scratch_frames: int | None = 1200,
    scratch_input_scale: float = 0.5,
    scratch_crop_top_frac: float = 0.5,
    device: str = "auto",
    progress: bool = True,
) -> dict:
    """Run (or resume) the ablation; return the table as a dict (see `format_ablation`)."""
    from semloco.demos.collect import writer_looks
    from semloco.perception.checkpoint import load_checkpoint
    from semloco.perception.policy import EMBEDDINGS
    from semloco.resources import default_segmentation_checkpoint

    bad = [e for e in embeddings if e not in EMBEDDINGS]
    if bad or seeds < 1:
        raise ValueError(f"unknown embeddings {bad} (known {EMBEDDINGS}) or seeds < 1 ({seeds})")
    work = Path(work)
    looks = writer_looks(demos) if demos is not None else "plain"  # recorded here: the plain look
    seg = Path(segmentation) if segmentation else default_segmentation_checkpoint(looks)
    load_checkpoint(seg, "segmentation")  # fail before any work
    demos, val_demos = _record_missing_demos(work, demos, val_demos, train_frames, val_frames, progress)
    settings = _Settings(epochs, scratch_epochs, scratch_frames, scratch_input_scale, scratch_crop_top_frac)
    t0 = time.perf_counter()
    runs = [
        _train_run(settings.train_config(emb, seed), work, demos, val_demos, seg, device, progress)
        for emb in embeddings
        for seed in range(seeds)
    ]
    report = {
        "seeds": seeds,
        "demos": str(demos),
        "val_demos": str(val_demos),
        "segmentation": str(seg),
        "settings": asdict(settings),
        "table": _table(runs, embeddings),
        "runs": runs,
        "seconds": round(time.perf_counter() - t0, 1),
    }
    write_report(work, "ablation", report, markdown=format_ablation(report))
    return report


def _record_missing_demos(
    work: Path,
    demos: Path | str | None,
    val_demos: Path | str | None,
    train_frames: int,
    val_frames: int,
    progress: bool,
) -> tuple[Path | str, Path | str]:
    """The training and validation folders; those not given are recorded into ``work``."""
    from semloco.demos.collect import collect

    if demos is None:
        demos = work / "demos_train"
        collect(demos, list(TRAIN_TRAILS), train_frames, seed=0, progress=progress)
    if val_demos is None:
        val_demos = work / "demos_val"
        collect(val_demos, list(VAL_TRAILS), val_frames, seed=1, progress=progress)
    return demos, val_demos


def _train_run(
    cfg: TrainConfig,
    work: Path,
    demos: Path | str,
    val_demos: Path | str,
    seg: Path,
    device: str,
    progress: bool,
) -> dict:
    """Train (or resume) one embedding and seed; its row of the report's ``runs``."""
    from semloco.perception.policy import SpeedPolicy
    from semloco.training.bc import train_speed_policy
    from semloco.training.evaluation import segment_r2

    scratch = cfg.embedding == "scratch"
    ckpt = work / "policies" / f"{cfg.embedding}-seed{cfg.seed}.pt"
    if progress:
        print(f"ablation: {cfg.embedding} seed {cfg.seed}", file=sys.stderr, flush=True)
    r = train_speed_policy(
        demos,
        ckpt,
        cfg,
        val_demos=val_demos,
        segmentation=None if scratch else seg,
        device=device,
        resume=True,
        progress=progress,
    )
    r2 = segment_r2(SpeedPolicy.from_checkpoint(ckpt), val_demos)["r2"]
    return {
        "embedding": cfg.embedding,
        "seed": cfg.seed,
        "val_mse": r["val_mse"],
        "train_mse": r["train_mse"],
        "segment_r2": r2,
        "epochs": cfg.epochs,
        "frames": r["frames"],
        "checkpoint": str(ckpt),
    }


def _table(runs: list[dict], embeddings: tuple[str, ...]) -> dict:
    """Per embedding: mean ± std of the final validation MSE over seeds, beside the paper's."""
    table = {}
    for emb in embeddings:
        mse = np.array([r["val_mse"] for r in runs if r["embedding"] == emb])
        r2 = np.array([r["segment_r2"] for r in runs if r["embedding"] == emb])
        table[emb] = {
            "val_mse_mean": round(float(mse.mean()), 4),
            "val_mse_std": round(float(mse.std(ddof=1)) if len(mse) > 1 else 0.0, 4),
            "segment_r2_mean": round(float(r2.mean()), 4),
            "paper_val_mse_mean": PAPER_VAL_MSE[emb][0],
            "paper_val_mse_std": PAPER_VAL_MSE[emb][1],
        }
    return table


def format_ablation(report: dict) -> str:
    """The report's Markdown: validation MSE per embedding, ours and the paper's."""
    rows = [
        [
            emb,
            f"{row['val_mse_mean']:.3f} ± {row['val_mse_std']:.3f}",
            f"{row['paper_val_mse_mean']:.3f} ± {row['paper_val_mse_std']:.3f}",
            f"{row['segment_r2_mean']:.3f}",
        ]
        for emb, row in report["table"].items()
    ]
    lines = [
        f"Perception ablation: validation MSE ((m/s)², final epoch, {report['seeds']} seeds, mean ± std)",
        "",
        markdown_table(["embedding", "ours", "paper", "per-segment R² (ours)"], rows),
    ]
    s = report["settings"]
    lines += [
        "",
        f"frozen kinds: {s['epochs']} epochs on every frame; scratch: {s['scratch_epochs']} epochs on "
        f"{s['scratch_frames'] or 'all'} frames, bottom {1 - s['scratch_crop_top_frac']:.0%} of the image "
        f"at {s['scratch_input_scale']:g}x resolution.",
    ]
    return "\n".join(lines) + "\n"
