"""Reading RUGD (and anything written in its layout, such as `offroad_sim`) from disk.

RUGD's layout::

    ROOT/RUGD_frames-with-annotations/<scene>/<scene>_<NNNNN>.png    camera frames (688×550)
    ROOT/RUGD_annotations/<scene>/<scene>_<NNNNN>.png                colour-coded labels
    ROOT/RUGD_annotation-colormap.txt                                 lines "id name R G B"

Labels are stored as colours; `RugdDataset` turns them into ids with the folder's own colour
map (and checks that map against RUGD's). Splits follow the usual scene split; scenes that are
not RUGD's (e.g. ``sim-000-004``) go to ``val`` when their last number is 4 mod 5.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from semloco.imageio import read_image
from semloco.terrain.rugd import NUM_RUGD_CLASSES, RUGD_CLASSES, RUGD_VOID

FRAMES_DIR = "RUGD_frames-with-annotations"
LABELS_DIR = "RUGD_annotations"
COLORMAP_FILE = "RUGD_annotation-colormap.txt"

RUGD_SPLITS: dict[str, tuple[str, ...]] = {
    "train": (
        "park-2",
        "trail",
        "trail-3",
        "trail-4",
        "trail-6",
        "trail-9",
        "trail-10",
        "trail-11",
        "trail-12",
        "trail-14",
        "trail-15",
        "village",
    ),
    "val": ("park-8", "trail-5"),
    "test": ("creek", "park-1", "trail-7", "trail-13"),
}
SPLITS = ("train", "val", "test", "all")


class RugdFormatError(ValueError):
    """A folder that is not in RUGD's layout, or a frame without its annotation."""


def read_colormap(path: Path | str) -> np.ndarray:
    """(25, 3) uint8 colour per id from ``RUGD_annotation-colormap.txt``, checked against RUGD."""
    path = Path(path)
    if not path.exists():
        raise RugdFormatError(f"{path}: missing (RUGD folders carry their colour map)")
    colors = np.zeros((NUM_RUGD_CLASSES, 3), np.uint8)
    seen = set()
    for n, line in enumerate(path.read_text().splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        try:
            idx, r, g, b = int(parts[0]), *(int(v) for v in parts[-3:])
        except ValueError as err:
            raise RugdFormatError(f"{path}:{n}: expected 'id name R G B', got {line!r}") from err
        if not 0 <= idx < NUM_RUGD_CLASSES:
            raise RugdFormatError(f"{path}:{n}: id {idx} outside 0…{NUM_RUGD_CLASSES - 1}")
        colors[idx] = (r, g, b)
        seen.add(idx)
    if seen != set(range(NUM_RUGD_CLASSES)):
        raise RugdFormatError(f"{path}: ids {sorted(set(range(NUM_RUGD_CLASSES)) - seen)} missing")
    expected = np.array([c for _, c in RUGD_CLASSES], np.uint8)
    if not np.array_equal(colors, expected):
        bad = [RUGD_CLASSES[i][0] for i in np.flatnonzero((colors != expected).any(1))]
        raise RugdFormatError(f"{path}: colours of {bad} differ from RUGD's colour map")
    return colors


def colors_to_ids(image: np.ndarray, colors: np.ndarray) -> np.ndarray:
    """(H, W, 3) colour-coded annotation → (H, W) uint8 ids; unknown colours become void."""
    key = (image[..., 0].astype(np.int32) << 16) | (image[..., 1].astype(np.int32) << 8) | image[..., 2]
    table = (colors[:, 0].astype(np.int32) << 16) | (colors[:, 1].astype(np.int32) << 8) | colors[:, 2]
    order = np.argsort(table)
    pos = np.clip(np.searchsorted(table[order], key), 0, len(table) - 1)
    ids = order[pos]
    return np.where(table[ids] == key, ids, RUGD_VOID).astype(np.uint8)


def _scene_split(scene: str) -> str:
    for split, scenes in RUGD_SPLITS.items():
        if scene in scenes:
            return split
    digits = "".join(ch for ch in scene.rsplit("-", 1)[-1] if ch.isdigit())
    return "val" if digits and int(digits) % 5 == 4 else "train"


@dataclass
class RugdDataset:
    """Frames and label-id images of one split of a RUGD-layout folder.

    Parameters
    ----------
    root : the folder holding ``RUGD_frames-with-annotations`` etc.
    split : ``train``, ``val``, ``test`` or ``all``.
    scale : resize factor applied on load (nearest for labels, area-averaging for frames when
        the factor is 1/k), to hold a smaller copy in memory.
    """

    root: Path
    split: str = "train"
    scale: float = 1.0

    def __post_init__(self):
        self.root = Path(self.root)
        if self.split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, got {self.split!r}")
        frames, labels = self.root / FRAMES_DIR, self.root / LABELS_DIR
        if not frames.is_dir() or not labels.is_dir():
            raise RugdFormatError(
                f"{self.root}: not a RUGD folder (needs {FRAMES_DIR}/ and {LABELS_DIR}/ side by side)"
            )
        self.colors = read_colormap(self.root / COLORMAP_FILE)
        self.items: list[tuple[Path, Path]] = []
        for scene_dir in sorted(p for p in frames.iterdir() if p.is_dir()):
            if self.split != "all" and _scene_split(scene_dir.name) != self.split:
                continue
            for f in sorted(scene_dir.glob("*.png")):
                ann = labels / scene_dir.name / f.name
                if not ann.exists():
                    raise RugdFormatError(f"{f}: no annotation at {ann}")
                self.items.append((f, ann))
        if not self.items:
            raise RugdFormatError(f"{self.root}: split {self.split!r} has no frames")

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """(frame (H, W, 3) uint8, ids (H, W) uint8)."""
        f, a = self.items[i]
        image, ann = read_image(f), read_image(a)
        if image.ndim != 3 or ann.ndim != 3 or image.shape[:2] != ann.shape[:2]:
            raise RugdFormatError(f"{f}: frame {image.shape} and annotation {ann.shape} do not match")
        ids = colors_to_ids(ann, self.colors)
        if self.scale != 1.0:
            image, ids = resize_pair(image, ids, self.scale)
        return image, ids

    def load_all(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        pairs = [self[i] for i in range(len(self))]
        return [p[0] for p in pairs], [p[1] for p in pairs]


def resize_pair(image: np.ndarray, ids: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Resize a frame (bilinear) and its id image (nearest) by ``scale``."""
    import torch
    from torch.nn import functional as F  # noqa: N812

    h, w = ids.shape
    size = (max(8, round(h * scale)), max(8, round(w * scale)))
    t = torch.from_numpy(image).permute(2, 0, 1)[None].float()
    img = F.interpolate(t, size=size, mode="bilinear", align_corners=False, antialias=scale < 1)
    lab = F.interpolate(torch.from_numpy(ids)[None, None].float(), size=size, mode="nearest")
    return (
        img[0].permute(1, 2, 0).round().clamp(0, 255).byte().numpy(),
        lab[0, 0].byte().numpy(),
    )
