"""Figures of the learned speed policy: speed maps over camera frames, demonstrations, training curves."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from semloco.bench.figures.base import new_figure
from semloco.control.gait import SPEED_CLIP_MPS

SPEED_CMAP = "RdYlGn"
"""Red (slow) → yellow → green (fast), over the policy's output range `SPEED_CLIP_MPS`."""


@dataclass(frozen=True)
class SpeedMapColumn:
    """One policy's speed maps over a figure's frames.

    Attributes
    ----------
    name : the column's title (e.g. the policy's embedding).
    speed_maps_mps : (N, h, w) per-pixel speeds (m/s), one map per frame.
    speeds_mps : (N,) the policy's commanded speed per frame (m/s).
    crop_top_frac : the fraction of image rows the map leaves out at the top.
    """

    name: str
    speed_maps_mps: np.ndarray
    speeds_mps: np.ndarray
    crop_top_frac: float = 0.0

    def __post_init__(self):
        maps, speeds = np.asarray(self.speed_maps_mps), np.asarray(self.speeds_mps)
        if maps.ndim != 3 or speeds.shape != (len(maps),):
            raise ValueError(
                f"{self.name}: need (N, h, w) maps and N speeds, got {maps.shape} and {speeds.shape}"
            )
        if not 0.0 <= self.crop_top_frac < 1.0:
            raise ValueError(f"{self.name}: crop_top_frac must be within [0, 1), got {self.crop_top_frac}")


def speed_map_figure(
    images: np.ndarray, columns: Sequence[SpeedMapColumn], commands_mps: Sequence[float] | None = None
) -> Figure:
    """Camera frames (rows) with each policy's speed map blended over them (columns).

    The first column is the frame itself (titled with the demonstrator's command when
    ``commands_mps`` is given); each further column one `SpeedMapColumn`, titled with the
    policy's commanded speed, the speed region outlined. One colour bar in m/s.
    """
    from semloco.perception.speed_head import trapezoid_mask  # torch: only for this figure

    images = np.asarray(images)
    if images.ndim != 4 or any(len(c.speeds_mps) != len(images) for c in columns):
        raise ValueError(f"need (N, H, W, 3) frames and N maps per column, got {images.shape}")
    n, H, W = images.shape[:3]
    ncol = 1 + len(columns)
    fig = new_figure(2.6 * ncol + 0.8, 1.6 * n + 0.6)
    axes = fig.subplots(n, ncol, squeeze=False)
    lo, hi = SPEED_CLIP_MPS
    region = trapezoid_mask(H, W)
    shown = None
    for i, img in enumerate(images):
        axes[i, 0].imshow(img)
        axes[i, 0].set_title(
            "frame" if commands_mps is None else f"frame · demonstrator {float(commands_mps[i]):.2f} m/s",
            fontsize=8,
        )
        for j, col in enumerate(columns, start=1):
            ax = axes[i, j]
            ax.imshow(img)
            top = col.crop_top_frac * H
            shown = ax.imshow(
                col.speed_maps_mps[i],
                cmap=SPEED_CMAP,
                vmin=lo,
                vmax=hi,
                alpha=0.55,
                extent=(-0.5, W - 0.5, H - 0.5, top - 0.5),
                interpolation="nearest",
            )
            ax.contour(region, levels=[0.5], colors="white", linewidths=1.0)
            ax.set_title(f"{col.name} · {float(col.speeds_mps[i]):.2f} m/s", fontsize=8)
        for ax in axes[i]:
            ax.set_axis_off()
            ax.set_xlim(-0.5, W - 0.5)
            ax.set_ylim(H - 0.5, -0.5)
    if shown is not None:
        fig.colorbar(shown, ax=axes, shrink=0.8, label="speed (m/s)")
    return fig


def demonstrations_figure(images: np.ndarray, speeds_mps: Sequence[float], columns: int = 4) -> Figure:
    """A grid of demonstration frames, each titled with the demonstrator's speed command (m/s)."""
    images = np.asarray(images)
    if images.ndim != 4 or len(speeds_mps) != len(images) or not len(images):
        raise ValueError(f"need (N ≥ 1, H, W, 3) frames and N speeds, got {images.shape}, {len(speeds_mps)}")
    if columns < 1:
        raise ValueError(f"columns must be ≥ 1, got {columns}")
    cols = min(columns, len(images))
    rows = -(-len(images) // cols)
    aspect = images.shape[1] / images.shape[2]
    fig = new_figure(2.4 * cols, 2.4 * aspect * rows + 0.4)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, img, v in zip(axes, images, speeds_mps, strict=False):
        ax.imshow(img)
        ax.set_title(f"command {float(v):.2f} m/s", fontsize=8)
    for ax in axes:
        ax.set_axis_off()
    return fig


# metric key → (axes it goes on, its line's label); the axes' y labels carry the units
_METRICS = {
    "train_mse": ("mse", "train"),
    "val_mse": ("mse", "validation"),
    "loss": ("loss", "train loss"),
    "miou": ("score", "validation mIoU"),
    "pixel_accuracy": ("score", "validation pixel accuracy"),
}
_AXES = {"mse": "MSE ((m/s)²)", "loss": "loss (cross-entropy)", "score": "score (0 to 1)"}


def training_curves_figure(log: Sequence[Mapping[str, float | None]], title: str = "") -> Figure:
    """Training curves from a training log (`semloco.training.logs.read_metrics_log`).

    ``log`` holds one mapping per epoch with an ``epoch`` key; behaviour cloning logs
    ``train_mse`` and ``val_mse``, segmentation pre-training ``loss``, ``miou`` and
    ``pixel_accuracy``. A repeated epoch (a resumed run) keeps its last entry. One axes per
    kind of metric (MSE in (m/s)², loss, score), x the epoch; a validation value of None
    (no validation set) is left out.
    """
    by_epoch = {int(row["epoch"]): row for row in log}
    if not by_epoch:
        raise ValueError("the training log has no epochs")
    epochs = sorted(by_epoch)
    present = [k for k in _METRICS if any(by_epoch[e].get(k) is not None for e in epochs)]
    kinds = list(dict.fromkeys(_METRICS[k][0] for k in present))
    if not kinds:
        raise ValueError(f"the training log has none of the metrics {sorted(_METRICS)}")
    fig = new_figure(4.6 * len(kinds), 3.4)
    axes = dict(zip(kinds, fig.subplots(1, len(kinds), squeeze=False)[0], strict=True))
    for key in present:
        kind, label = _METRICS[key]
        pts = [(e, by_epoch[e][key]) for e in epochs if by_epoch[e].get(key) is not None]
        x, y = zip(*pts, strict=True)
        axes[kind].plot(x, y, marker="o" if len(pts) < 30 else None, label=label)
    for kind, ax in axes.items():
        ax.set_xlabel("epoch")
        ax.set_ylabel(_AXES[kind])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def contact_sheet_figure(
    frames: Mapping[str, Sequence[np.ndarray]], columns: Sequence[str], title: str = ""
) -> Figure:
    """A grid of camera frames: one row per terrain class or transition (``frames``' keys, in
    order), one column per look (``columns`` titles them: e.g. "plain", "train 1", "held-out 1")."""
    names = list(frames)
    if not names or any(len(frames[n]) != len(columns) for n in names):
        raise ValueError(
            f"every row needs one frame per column ({len(columns)}), got {[len(frames[n]) for n in names]}"
        )
    first = np.asarray(frames[names[0]][0])
    aspect = first.shape[0] / first.shape[1]
    fig = new_figure(1.9 * len(columns) + 0.9, 1.9 * aspect * len(names) + 0.5)
    axes = fig.subplots(len(names), len(columns), squeeze=False)
    for r, name in enumerate(names):
        for c, img in enumerate(frames[name]):
            ax = axes[r, c]
            ax.imshow(np.asarray(img))
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(columns[c], fontsize=8)
            if c == 0:
                ax.set_ylabel(name, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig
