"""The speed head: a per-pixel MLP on the semantic embedding gives a speed map; the commanded
speed is the map's mean over a fixed trapezoid at the bottom of the image (paper §4.2)."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn


def trapezoid_mask(height: int, width: int) -> np.ndarray:
    """Boolean (height, width) mask of the speed region.

    The authors give the vertices (x, y) = (0.25H, H), (0.75H, H), (0.6H, 0.75H), (0.4H, 0.75H),
    with x scaled by the image *height* H. Read from the left edge of a 424×240 image that
    region would sit left of centre; we measure x within an H-wide square centred in the image
    (our choice), so the region lies straight ahead of the robot, about 1 m × 0.3 m of ground.
    """
    H, W = height, width
    ys, xs = np.mgrid[0:H, 0:W].astype(float)
    ys, xs = ys + 0.5, xs + 0.5  # pixel centres
    x0 = (W - H) / 2.0  # the vertices' x are given for an H-wide square centred in the image
    t = np.clip((ys - 0.75 * H) / (0.25 * H), 0.0, 1.0)  # 0 at the top edge, 1 at the bottom
    left = x0 + H * (0.4 + (0.25 - 0.4) * t)
    right = x0 + H * (0.6 + (0.75 - 0.6) * t)
    return (ys >= 0.75 * H) & (xs >= left) & (xs <= right)


class SpeedHead(nn.Module):
    """Per-pixel MLP (authors: 48 → 20 ReLU → 1) from embedding to a speed map."""

    def __init__(self, in_channels: int = 48, hidden: int = 20):
        super().__init__()
        self.mlp = nn.Sequential(
            nn.Conv2d(in_channels, hidden, 1), nn.ReLU(inplace=True), nn.Conv2d(hidden, 1, 1)
        )

    def forward(self, embedding: torch.Tensor) -> torch.Tensor:
        """(N, C, h, w) embedding → (N, h, w) speed map (m/s)."""
        return self.mlp(embedding)[:, 0]


def region_speed(speed_map: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of each (N, h, w) speed map over the boolean (h, w) region mask → (N,)."""
    if mask.shape != speed_map.shape[1:] or not bool(mask.any()):
        raise ValueError(
            f"region mask {tuple(mask.shape)} must match the map {tuple(speed_map.shape[1:])} "
            "and select at least one pixel"
        )
    return speed_map[:, mask].mean(dim=1)
