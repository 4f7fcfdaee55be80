"""Behaviour cloning of the speed policy from demonstrations (paper §4.2).

Loss: MSE between the speed map's region mean and the demonstrator's forward-speed command;
Adam, batch 32, lr 1e-3, 60 epochs. For the frozen kinds (``hidden``, ``class-label``) the head
trains on cached region features (`semloco.training.features`), so an epoch costs a few
milliseconds; ``scratch`` trains the whole FCHarDNet on the images.

A checkpoint is rewritten (atomically) after every epoch with the optimiser and RNG state;
``resume=True`` continues from it (`semloco.training.checkpoints`).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from semloco.demos.collect import writer_looks
from semloco.demos.dataset import DatasetError, DemoDataset
from semloco.perception.checkpoint import resolve_device
from semloco.perception.fchardnet import FCHarDNet
from semloco.perception.policy import EMBEDDINGS, SpeedPolicy, feature_channels
from semloco.perception.segload import load_backbone
from semloco.perception.speed_head import SpeedHead
from semloco.resources import default_segmentation_checkpoint
from semloco.terrain.rugd import NUM_RUGD_CLASSES
from semloco.training.checkpoints import restore_policy_run, save_policy_epoch
from semloco.training.features import BcTensors, training_inputs
from semloco.training.logs import MetricsLog


@dataclass(frozen=True)
class TrainConfig:
    """Behaviour-cloning recipe (defaults: the paper's)."""

    embedding: str = "hidden"
    epochs: int = 60
    batch_size: int = 32
    lr: float = 1e-3
    seed: int = 0
    scratch_input_scale: float = 1.0
    """``scratch`` only: input resize (0.5 on a CPU)."""
    scratch_crop_top_frac: float = 0.0
    """``scratch`` only: drop this top fraction of rows (0.5 on a CPU; the region is the bottom quarter)."""
    max_frames: int | None = None
    """Use at most this many training frames (evenly spread), for reduced-size runs."""

    def __post_init__(self):
        if self.embedding not in EMBEDDINGS:
            raise ValueError(f"embedding must be one of {EMBEDDINGS}, got {self.embedding!r}")
        if self.epochs < 1 or self.batch_size < 1 or not self.lr > 0:
            raise ValueError(
                "epochs and batch_size must be ≥ 1 and lr > 0, got "
                f"{self.epochs}, {self.batch_size}, {self.lr}"
            )


@dataclass(frozen=True, eq=False)
class _Run:
    """One behaviour-cloning run: the policy, what it trains on, its optimiser and RNG."""

    policy: SpeedPolicy
    data: BcTensors
    optimizer: torch.optim.Optimizer
    rng: torch.Generator
    device: torch.device

    @property
    def frozen(self) -> bool:
        return self.policy.embedding != "scratch"


def initial_policy(
    cfg: TrainConfig, segmentation: Path | None, image_size: tuple[int, int], device: torch.device
) -> SpeedPolicy:
    """The untrained policy of ``cfg``: a fresh FCHarDNet (``scratch``) or the frozen one of
    the ``segmentation`` checkpoint, and a fresh head, each seeded from ``cfg.seed``."""
    if cfg.embedding == "scratch":
        torch.manual_seed(cfg.seed)
        backbone = FCHarDNet(NUM_RUGD_CLASSES)
        scale, crop = cfg.scratch_input_scale, cfg.scratch_crop_top_frac
    else:
        if segmentation is None:
            raise ValueError(f"embedding {cfg.embedding!r} needs a pre-trained segmentation checkpoint")
        backbone = load_backbone(segmentation)
        backbone.requires_grad_(False)
        scale, crop = 1.0, 0.0
    torch.manual_seed(cfg.seed + 1)
    head = SpeedHead(feature_channels(cfg.embedding))
    return SpeedPolicy(backbone, head, cfg.embedding, image_size, scale, crop).to(device)


def train_speed_policy(
    demos: Path | str,
    out: Path | str,
    config: TrainConfig | None = None,
    *,
    val_demos: Path | str | None = None,
    segmentation: Path | str | None = None,
    device: str = "auto",
    resume: bool = False,
    progress: bool = True,
    cache_dir: Path | str | None = None,
    tensorboard_dir: Path | str | None = None,
) -> dict:
    """Train a speed policy by behaviour cloning; write it to ``out``; return its metrics.

    Parameters
    ----------
    demos : the training demonstration folder.
    out : the speed-policy checkpoint to write (rewritten after every epoch).
    config : the recipe (default: the paper's).
    val_demos : a demonstration folder from another trail, as in the paper: gives the
        validation MSE after every epoch; the final epoch's is ``val_mse``.
    segmentation : the pre-trained segmentation checkpoint the frozen kinds embed with (None:
        the one shipped with semloco for the folder's looks,
        `semloco.resources.default_segmentation_checkpoint`, as ``semloco train`` takes it);
        ``scratch`` reads none.
    device : ``auto``, ``cpu`` or ``cuda``.
    resume : continue ``out`` from its last epoch; without it an existing ``out`` is an error.
    progress : progress bars and per-epoch lines.
    cache_dir : the region-feature cache (default ``DEMOS/cache``).
    tensorboard_dir : also log TensorBoard scalars here.

    Returns
    -------
    The final epoch's ``epoch``, ``train_mse``, ``val_mse``, and ``frames``, ``seconds``,
    ``out``, ``embedding``.
    """
    cfg = config or TrainConfig()
    dev = resolve_device(device)
    out = Path(out)
    image_size = _image_size(demos, val_demos)  # refuses a training folder of held-out looks
    seg = None
    if cfg.embedding != "scratch":
        seg = Path(segmentation) if segmentation else default_segmentation_checkpoint(writer_looks(demos))
    policy = initial_policy(cfg, seg, image_size, dev)
    data = training_inputs(
        policy,
        demos,
        val_demos,
        segmentation=seg,
        max_frames=cfg.max_frames,
        cache_dir=cache_dir,
        progress=progress,
    )
    if not (resume and out.exists()):
        # start the head at the mean command: the loss then begins at the data's variance
        with torch.no_grad():
            policy.head.mlp[-1].bias.fill_(float(data.train_y.float().mean()))
    frozen = cfg.embedding != "scratch"
    params = list(policy.head.parameters()) + ([] if frozen else list(policy.backbone.parameters()))
    opt = torch.optim.Adam(params, lr=cfg.lr)
    run = _Run(policy, data, opt, torch.Generator().manual_seed(cfg.seed), dev)
    meta = {
        "config": json.loads(json.dumps(asdict(cfg))),
        "demos": str(demos),
        "val_demos": str(val_demos) if val_demos else None,
        "segmentation": str(seg) if seg else None,
    }
    start, history = _start_or_resume(run, out, cfg, meta, resume)
    return _fit(run, cfg, out, meta, start, history, progress=progress, tensorboard_dir=tensorboard_dir)


def _image_size(demos: Path | str, val_demos: Path | str | None) -> tuple[int, int]:
    """The demonstrations' (width, height); the validation folder's must be the same. A
    training folder recorded under held-out looks is refused: those looks are for judging."""
    train_ds = DemoDataset(demos)
    if train_ds.header.get("looks") == "heldout":
        raise DatasetError(
            f"{demos}: recorded under the held-out looks, which no policy may train on; "
            "record training demonstrations with --looks train (held-out folders go to --val-demos)"
        )
    val_ds = DemoDataset(val_demos) if val_demos else None
    if val_ds is not None and val_ds.image_size != train_ds.image_size:
        raise DatasetError(
            f"{val_demos}: images {val_ds.image_size} differ from {demos}'s {train_ds.image_size}"
        )
    return train_ds.image_size


def _start_or_resume(run: _Run, out: Path, cfg: TrainConfig, meta: dict, resume: bool) -> tuple[int, list]:
    """(finished epochs, history): restored from ``out`` when resuming, else a fresh start."""
    if resume and out.exists():
        return restore_policy_run(
            out, run.policy, run.optimizer, run.rng, meta=meta, embedding=cfg.embedding, device=run.device
        )
    if out.exists():
        raise FileExistsError(
            f"{out} exists: pass resume=True (--resume) to continue it, or choose another --out"
        )
    return 0, []


def _fit(
    run: _Run,
    cfg: TrainConfig,
    out: Path,
    meta: dict,
    start: int,
    history: list[dict],
    *,
    progress: bool,
    tensorboard_dir: Path | str | None,
) -> dict:
    """Epochs ``start`` … ``cfg.epochs``, each logged and checkpointed; the final metrics."""
    log = MetricsLog(out.with_suffix(".log.jsonl"), tensorboard_dir)
    t0 = time.perf_counter()
    metrics = history[-1] if history else {}
    for epoch in range(start, cfg.epochs):
        metrics = {
            "epoch": epoch + 1,
            "train_mse": _train_epoch(run, cfg, epoch, progress),
            "val_mse": _val_mse(run),
        }
        history.append(metrics)
        log.write(epoch + 1, metrics)
        save_policy_epoch(
            run.policy,
            out,
            optimizer=run.optimizer,
            rng=run.rng,
            epoch=epoch + 1,
            history=history,
            metrics=metrics,
            meta=meta,
        )
        if progress and (run.frozen is False or (epoch + 1) % 10 == 0 or epoch + 1 == cfg.epochs):
            print(
                f"{cfg.embedding} epoch {epoch + 1}: train MSE {metrics['train_mse']:.4f}  "
                f"val MSE {metrics['val_mse']}",
                flush=True,
            )
    return {
        **metrics,
        "frames": len(run.data.train_y),
        "seconds": round(time.perf_counter() - t0, 2),
        "out": str(out),
        "embedding": cfg.embedding,
    }


def _train_epoch(run: _Run, cfg: TrainConfig, epoch: int, progress: bool) -> float:
    """One pass over the training frames in a fresh random order; the mean batch MSE."""
    from tqdm import tqdm

    run.policy.train()
    if run.frozen:
        run.policy.backbone.eval()  # frozen batch-norm statistics
    n = len(run.data.train_y)
    order = torch.randperm(n, generator=run.rng)
    losses = []
    bar = tqdm(
        range(math.ceil(n / cfg.batch_size)),
        desc=f"train {cfg.embedding} {epoch + 1}/{cfg.epochs}",
        leave=False,
        disable=not progress or run.frozen,
    )
    for s in bar:
        idx = order[s * cfg.batch_size : (s + 1) * cfg.batch_size]
        if not run.frozen and len(idx) < 2:
            continue
        loss = _batch_loss(run, run.data.train_x[idx], run.data.train_y[idx])
        run.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        run.optimizer.step()
        losses.append(loss.item())
    return round(float(np.mean(losses)), 6)


def _batch_loss(run: _Run, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """MSE of the region mean against the commands ``y`` for region features or images ``x``."""
    if run.frozen:
        x, y = x.to(run.device), y.to(run.device)
        # x: (B, P, C) region features → per-pixel head → region mean
        s = run.policy.head.mlp(x.float().permute(0, 2, 1)[..., None])[:, 0, :, 0].mean(1)
        return torch.mean((s - y) ** 2)
    _, s = run.policy(x)
    return torch.mean((s - y.to(run.device)) ** 2)


@torch.inference_mode()
def _val_mse(run: _Run) -> float | None:
    """The validation MSE over every validation frame (None without validation demos)."""
    if run.data.val_y is None:
        return None
    run.policy.eval()
    val_x, val_y = run.data.val_x, run.data.val_y
    total = 0.0
    for i in range(0, len(val_y), 64):
        total += float(_batch_loss(run, val_x[i : i + 64], val_y[i : i + 64])) * len(val_y[i : i + 64])
    return round(total / len(val_y), 6)
