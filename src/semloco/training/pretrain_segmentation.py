"""Segmentation pre-training of FCHarDNet on a RUGD-layout folder (the paper's recipe).

Adam (lr 1e-3), cross-entropy over the 24 RUGD classes (void pixels ignored), random scale,
crop, flip and colour jitter; mIoU on the validation split after every epoch; the checkpoint is
rewritten atomically after every epoch with the optimiser and RNG state, so ``resume=True``
continues an interrupted run where its last finished epoch left off.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F  # noqa: N812

from semloco.perception.checkpoint import load_checkpoint, resolve_device, save_checkpoint
from semloco.perception.fchardnet import FCHarDNet, to_input
from semloco.perception.segload import load_backbone
from semloco.segmentation.offroad_sim import offroad_looks
from semloco.segmentation.rugd import RugdDataset
from semloco.terrain.rugd import NUM_RUGD_CLASSES, RUGD_CLASSES, RUGD_VOID
from semloco.training.checkpoints import restore_segmentation_run, save_segmentation_epoch
from semloco.training.logs import MetricsLog


@dataclass(frozen=True)
class PretrainConfig:
    """Recipe (``train/pretrain_*.toml`` hold the paper-size and CPU-size ones)."""

    epochs: int = 100
    batch_size: int = 10
    lr: float = 1e-3
    crop_hw: tuple[int, int] = (256, 256)
    scale_range: tuple[float, float] = (0.5, 1.5)
    jitter: float = 0.3
    """Brightness / contrast / saturation jitter (± fraction)."""
    load_scale: float = 1.0
    """Resize applied when frames are loaded (0.5 holds RUGD at 344x275)."""
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(self, "crop_hw", tuple(int(v) for v in self.crop_hw))  # TOML gives lists
        object.__setattr__(self, "scale_range", tuple(float(v) for v in self.scale_range))
        if self.epochs < 1 or self.batch_size < 1 or not self.lr > 0:
            raise ValueError(
                f"epochs, batch_size must be ≥ 1 and lr > 0 (got {self.epochs}, {self.batch_size}, {self.lr})"
            )
        if min(self.crop_hw) < 32:
            raise ValueError(f"crop_hw must be at least 32x32, got {self.crop_hw}")


def augment(
    images: list[np.ndarray], labels: list[np.ndarray], cfg: PretrainConfig, g: torch.Generator
) -> tuple[torch.Tensor, torch.Tensor]:
    """A training batch: random scale, crop (void padding), horizontal flip, colour jitter."""
    ch, cw = cfg.crop_hw
    xs, ys = [], []
    for img, lab in zip(images, labels, strict=True):
        s = float(torch.empty(1).uniform_(*cfg.scale_range, generator=g))
        x = torch.from_numpy(img).permute(2, 0, 1)[None].float()
        y = torch.from_numpy(lab)[None, None].float()
        h, w = max(8, round(lab.shape[0] * s)), max(8, round(lab.shape[1] * s))
        x = F.interpolate(x, size=(h, w), mode="bilinear", align_corners=False)
        y = F.interpolate(y, size=(h, w), mode="nearest")
        ph, pw = max(0, ch - h), max(0, cw - w)
        if ph or pw:
            x = F.pad(x, (0, pw, 0, ph), value=127.0)
            y = F.pad(y, (0, pw, 0, ph), value=float(RUGD_VOID))
        top = int(torch.randint(0, x.shape[2] - ch + 1, (1,), generator=g))
        left = int(torch.randint(0, x.shape[3] - cw + 1, (1,), generator=g))
        x, y = x[..., top : top + ch, left : left + cw], y[..., top : top + ch, left : left + cw]
        if torch.rand(1, generator=g) < 0.5:
            x, y = x.flip(-1), y.flip(-1)
        j = cfg.jitter
        bright, contrast, sat = (1 + j * (2 * torch.rand(3, generator=g) - 1)).tolist()
        grey = x.mean(1, keepdim=True)
        x = grey + (x - grey) * sat
        x = (x - x.mean()) * contrast + x.mean()
        x = (x * bright).clamp(0, 255)
        xs.append(x)
        ys.append(y)
    x = torch.cat(xs).round().byte().permute(0, 2, 3, 1)
    return to_input(x), torch.cat(ys)[:, 0].long()


@torch.inference_mode()
def evaluate_miou(model: FCHarDNet, images, labels, device, batch: int = 4) -> dict:
    """Mean IoU over classes present in the labels or the predictions (void excluded)."""
    model.eval()
    inter = np.zeros(NUM_RUGD_CLASSES)
    union = np.zeros(NUM_RUGD_CLASSES)
    correct = total = 0
    for i in range(0, len(images), batch):
        x = to_input(torch.from_numpy(np.stack(images[i : i + batch]))).to(device)
        pred = model(x).argmax(1).cpu().numpy()
        y = np.stack(labels[i : i + batch])
        valid = y != RUGD_VOID
        for c in range(1, NUM_RUGD_CLASSES):
            p, t = (pred == c) & valid, (y == c) & valid
            inter[c] += np.sum(p & t)
            union[c] += np.sum(p | t)
        correct += int(np.sum((pred == y) & valid))
        total += int(valid.sum())
    present = union > 0
    iou = np.where(present, inter / np.maximum(union, 1), np.nan)
    return {
        "miou": round(float(np.nanmean(iou[1:])), 4),
        "pixel_accuracy": round(correct / max(total, 1), 4),
        "iou": {
            RUGD_CLASSES[c][0]: round(float(iou[c]), 4) for c in range(1, NUM_RUGD_CLASSES) if present[c]
        },
    }


def pretrain(
    data: Path | str,
    out: Path | str,
    config: PretrainConfig | None = None,
    device: str = "auto",
    resume: bool = False,
    progress: bool = True,
    val_data: Path | str | None = None,
    tensorboard_dir: Path | str | None = None,
) -> dict:
    """Pre-train FCHarDNet on the RUGD-layout folder ``data``; write the checkpoint to ``out``.

    Returns the final metrics (``miou``, ``pixel_accuracy``, per-class ``iou``, ``epochs``,
    ``seconds``). The validation split is ``data``'s ``val`` split unless ``val_data`` is given.
    """
    cfg = config or PretrainConfig()
    if offroad_looks(data) == "heldout":
        raise ValueError(
            f"{data} was drawn under the held-out looks: those are for scoring (--val-data), never for "
            "training; draw the training set with --looks train"
        )
    dev = resolve_device(device)
    out = Path(out)
    train_set = RugdDataset(data, "train", scale=cfg.load_scale)
    val_set = RugdDataset(val_data or data, "val", scale=cfg.load_scale)
    torch.manual_seed(cfg.seed)
    model = FCHarDNet(NUM_RUGD_CLASSES).to(dev)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    g = torch.Generator().manual_seed(cfg.seed)
    start_epoch, history = 0, []
    if resume and out.exists():
        start_epoch, history = restore_segmentation_run(
            out, model, opt, g, config=_jsonable(asdict(cfg)), device=dev
        )
    elif out.exists() and not resume:
        raise FileExistsError(
            f"{out} exists: pass resume=True (--resume) to continue it, or choose another --out"
        )
    train_images, train_labels = train_set.load_all()
    val_images, val_labels = val_set.load_all()
    log = MetricsLog(out.with_suffix(".log.jsonl"), tensorboard_dir)
    t0 = time.perf_counter()
    metrics = history[-1] if history else {}
    for epoch in range(start_epoch, cfg.epochs):
        loss = _train_epoch(
            model, opt, g, cfg, train_images, train_labels, epoch=epoch, device=dev, progress=progress
        )
        metrics = {"epoch": epoch + 1, "loss": loss, **evaluate_miou(model, val_images, val_labels, dev)}
        history.append(metrics)
        save_segmentation_epoch(
            out,
            model,
            optimizer=opt,
            rng=g,
            epoch=epoch + 1,
            history=history,
            config=_jsonable(asdict(cfg)),
            data=str(data),
            metrics=metrics,
        )
        log.write(epoch + 1, {k: v for k, v in metrics.items() if k != "iou"})
        if progress:
            print(
                f"epoch {epoch + 1}: loss {metrics['loss']:.3f}  val mIoU {metrics['miou']:.3f}", flush=True
            )
    log.close()
    return {**metrics, "epochs": cfg.epochs, "seconds": round(time.perf_counter() - t0, 1), "out": str(out)}


def _train_epoch(
    model: FCHarDNet,
    opt: torch.optim.Optimizer,
    g: torch.Generator,
    cfg: PretrainConfig,
    images: list[np.ndarray],
    labels: list[np.ndarray],
    *,
    epoch: int,
    device: torch.device,
    progress: bool,
) -> float:
    """One pass over the training frames in a fresh random order, augmented; the mean loss."""
    from tqdm import tqdm

    model.train()
    order = torch.randperm(len(images), generator=g).tolist()
    losses = []
    steps = math.ceil(len(images) / cfg.batch_size)
    bar = tqdm(range(steps), desc=f"pretrain {epoch + 1}/{cfg.epochs}", disable=not progress, leave=False)
    for s in bar:
        idx = order[s * cfg.batch_size : (s + 1) * cfg.batch_size]
        if len(idx) < 2:  # batch norm needs two samples
            continue
        x, y = augment([images[i] for i in idx], [labels[i] for i in idx], cfg, g)
        loss = F.cross_entropy(model(x.to(device)), y.to(device), ignore_index=RUGD_VOID)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        losses.append(loss.item())
        bar.set_postfix(loss=f"{losses[-1]:.3f}")
    return round(float(np.mean(losses)), 4)


def _jsonable(d: dict) -> dict:
    return json.loads(json.dumps(d))


def load_segmentation(path: Path | str, map_location="cpu") -> FCHarDNet:
    """The `FCHarDNet` of a ``segmentation`` checkpoint, in eval mode."""
    return load_backbone(path, map_location)


def load_recipe(path: Path | str):
    """(`OffroadSimConfig`, `PretrainConfig`) from a recipe TOML (``train/pretrain_*.toml``)."""
    import tomllib

    from semloco.config import from_mapping
    from semloco.segmentation.offroad_sim import OffroadSimConfig

    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ValueError(f"cannot read recipe {path}: {err}") from err
    unknown = sorted(set(data) - {"offroad_sim", "pretrain"})
    if unknown:
        raise ValueError(f"{path}: unknown table(s) {unknown} (known: offroad_sim, pretrain)")
    return (
        from_mapping(OffroadSimConfig, data.get("offroad_sim", {}), "offroad_sim."),
        from_mapping(PretrainConfig, data.get("pretrain", {}), "pretrain."),
    )


def export_segmentation(checkpoint: Path | str, out: Path | str, half: bool = True) -> Path:
    """A weights-only copy of a segmentation checkpoint (float16 by default: ~8 MB), with its
    metrics and recipe, for shipping; it loads like the full one (no optimiser, not resumable)."""
    ck = load_checkpoint(checkpoint, "segmentation")
    weights = {k: (v.half() if half and v.is_floating_point() else v) for k, v in ck["state_dict"].items()}
    return save_checkpoint(
        out,
        "segmentation",
        {
            "num_classes": ck["num_classes"],
            "state_dict": weights,
            "epoch": ck["epoch"],
            "history": ck["history"],
            "config": ck["config"],
            "metrics": ck["metrics"],
            "data": ck.get("data"),
            "exported_from": str(checkpoint),
        },
    )
