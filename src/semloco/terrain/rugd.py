"""The RUGD label set (24 classes + void) with its annotation colours.

Facts from the RUGD dataset's colour map (`RUGD_annotation-colormap.txt`): ids 0–24.
"""

from __future__ import annotations

import numpy as np

RUGD_CLASSES: tuple[tuple[str, tuple[int, int, int]], ...] = (
    ("void", (0, 0, 0)),
    ("dirt", (108, 64, 20)),
    ("sand", (255, 229, 204)),
    ("grass", (0, 102, 0)),
    ("tree", (0, 255, 0)),
    ("pole", (0, 153, 153)),
    ("water", (0, 128, 255)),
    ("sky", (0, 0, 255)),
    ("vehicle", (255, 255, 0)),
    ("container/generic-object", (255, 0, 127)),
    ("asphalt", (64, 64, 64)),
    ("gravel", (255, 128, 0)),
    ("building", (255, 0, 0)),
    ("mulch", (153, 76, 0)),
    ("rock-bed", (102, 102, 0)),
    ("log", (102, 0, 0)),
    ("bicycle", (0, 255, 128)),
    ("person", (204, 153, 255)),
    ("fence", (102, 0, 204)),
    ("bush", (255, 153, 204)),
    ("sign", (0, 102, 102)),
    ("rock", (153, 204, 255)),
    ("bridge", (102, 255, 255)),
    ("concrete", (101, 101, 11)),
    ("picnic-table", (114, 85, 47)),
)
"""(name, (R, G, B)) by RUGD id."""

RUGD_VOID = 0
RUGD_SKY = 7
RUGD_TREE = [name for name, _ in RUGD_CLASSES].index("tree")
NUM_RUGD_CLASSES = len(RUGD_CLASSES)


def rugd_palette() -> np.ndarray:
    """(25, 3) uint8 colour per RUGD id, for colouring label images."""
    return np.array([color for _, color in RUGD_CLASSES], dtype=np.uint8)


def colorize_labels(labels: np.ndarray) -> np.ndarray:
    """An (H, W) RUGD-id image as (H, W, 3) uint8 colours."""
    return rugd_palette()[np.clip(labels, 0, NUM_RUGD_CLASSES - 1)]
