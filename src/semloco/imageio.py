"""Image files through Pillow: `read_image` reads any format Pillow does, `write_png` writes PNG.

The package's one place where arrays become image files and back; figures are written by
`semloco.bench.figures.save_figure` (matplotlib).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image


class ImageReadError(ValueError):
    """An image file that cannot be decoded, with the path and the reason."""


def _pil_image(image: np.ndarray) -> Image.Image:
    img = np.ascontiguousarray(image)
    if img.dtype != np.uint8 or img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] != 3):
        raise ValueError(f"an image must be (H, W) or (H, W, 3) uint8, got {img.dtype} {img.shape}")
    return Image.fromarray(img)


def _as_array(im: Image.Image) -> np.ndarray:
    """(H, W) for grey, (H, W, 3) for everything else (palette and alpha resolved); a writable
    copy (Pillow's own buffer is read-only)."""
    return np.array(im if im.mode in ("L", "RGB") else im.convert("RGB"), dtype=np.uint8)


def write_png(path: Path | str, image: np.ndarray) -> Path:
    """Write an (H, W, 3) or (H, W) uint8 ``image`` as a PNG file (parent folders are created)."""
    pil = _pil_image(image)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    pil.save(path, format="PNG")
    return path


def read_image(path: Path | str) -> np.ndarray:
    """Read an image file as uint8 (H, W, 3), or (H, W) for grey; `ImageReadError` names a file
    that is missing or not an image."""
    path = Path(path)
    try:
        with Image.open(path) as im:
            return _as_array(im)
    except OSError as err:  # Pillow's UnidentifiedImageError is an OSError too
        raise ImageReadError(f"{path}: cannot read image ({err})") from err
