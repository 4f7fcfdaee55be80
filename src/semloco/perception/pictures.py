"""Pictures for people: speed maps over camera frames, and contact sheets of demonstrations.

Pure numpy (written with `semloco.imageio.write_png`); digits come from a 3×5 bitmap font.
"""

from __future__ import annotations

import numpy as np

from semloco.control.gait import SPEED_CLIP_MPS
from semloco.perception.speed_head import trapezoid_mask

_GLYPHS = {  # 3 wide × 5 high, rows top to bottom
    "0": "111101101101111",
    "1": "010110010010111",
    "2": "111001111100111",
    "3": "111001111001111",
    "4": "101101111001001",
    "5": "111100111001111",
    "6": "111100111101111",
    "7": "111001010010010",
    "8": "111101111101111",
    "9": "111101111001111",
    ".": "000000000000010",
    " ": "000000000000000",
    "-": "000000111000000",
    "m": "000000111111101",
    "/": "001001010100100",
    "s": "000111100011110",
}


def draw_text(
    image: np.ndarray,
    text: str,
    x: int,
    y: int,
    scale: int = 2,
    color: tuple[int, int, int] = (255, 255, 255),
) -> np.ndarray:
    """Draw ``text`` (digits, '.', '-', ' ', 'm', '/', 's') at (x, y) in place, on a dark box."""
    h, w = image.shape[:2]
    box_w, box_h = (4 * len(text) + 1) * scale, 7 * scale
    image[max(0, y - scale) : min(h, y - scale + box_h), max(0, x - scale) : min(w, x - scale + box_w)] //= 3
    for i, ch in enumerate(text):
        bits = _GLYPHS.get(ch, _GLYPHS[" "])
        for r in range(5):
            for c in range(3):
                if bits[r * 3 + c] == "1":
                    y0, x0 = y + r * scale, x + (4 * i + c) * scale
                    image[y0 : y0 + scale, x0 : x0 + scale] = color
    return image


def speed_colors(speed_mps: np.ndarray) -> np.ndarray:
    """Red (0.5 m/s, slow) → yellow → green (2 m/s, fast), as float RGB in [0, 255]."""
    lo, hi = SPEED_CLIP_MPS
    t = np.clip((np.asarray(speed_mps, float) - lo) / (hi - lo), 0, 1)[..., None]
    red, yellow, green = np.array([220, 40, 30.0]), np.array([240, 220, 40.0]), np.array([40, 190, 60.0])
    return np.where(t < 0.5, red + (yellow - red) * (2 * t), yellow + (green - yellow) * (2 * t - 1))


def overlay_speed_map(
    image: np.ndarray,
    speed_map: np.ndarray,
    speed_mps: float | None = None,
    alpha: float = 0.5,
    crop_top_frac: float = 0.0,
) -> np.ndarray:
    """The camera frame with the speed map blended over it (upsampled to the frame), the speed
    region outlined and, if given, the commanded speed written in the corner."""
    H, W = image.shape[:2]
    top = round(crop_top_frac * H)
    hm, wm = speed_map.shape
    ys = ((np.arange(H - top) + 0.5) * hm / (H - top)).astype(int)
    xs = ((np.arange(W) + 0.5) * wm / W).astype(int)
    colors = speed_colors(speed_map[np.ix_(ys, xs)])
    out = image.astype(float)
    out[top:] = (1 - alpha) * out[top:] + alpha * colors
    region = trapezoid_mask(H, W)
    edge = region & ~(
        np.roll(region, 1, 0) & np.roll(region, -1, 0) & np.roll(region, 1, 1) & np.roll(region, -1, 1)
    )
    out[edge] = 255
    out = out.round().clip(0, 255).astype(np.uint8)
    if speed_mps is not None:
        draw_text(out, f"{speed_mps:.2f}", 6, 6)
    return out


def contact_sheet(images: np.ndarray, speeds: np.ndarray, columns: int = 4, downscale: int = 2) -> np.ndarray:
    """A grid of frames (every ``downscale``-th pixel) with each frame's speed command written on it."""
    tiles = []
    for img, v in zip(images, speeds, strict=True):
        t = np.ascontiguousarray(img[::downscale, ::downscale])
        tiles.append(draw_text(t, f"{float(v):.2f}", 4, 4))
    h, w = tiles[0].shape[:2]
    rows = -(-len(tiles) // columns)
    sheet = np.zeros((rows * (h + 2), columns * (w + 2), 3), np.uint8)
    for k, t in enumerate(tiles):
        r, c = divmod(k, columns)
        sheet[r * (h + 2) : r * (h + 2) + h, c * (w + 2) : c * (w + 2) + w] = t
    return sheet
