"""Load the FCHarDNet of a ``segmentation`` checkpoint (shared by training, benches and policies)."""

from __future__ import annotations

from pathlib import Path

from semloco.perception.checkpoint import load_checkpoint
from semloco.perception.fchardnet import FCHarDNet


def load_backbone(path: Path | str, map_location: str = "cpu") -> FCHarDNet:
    """The `FCHarDNet` stored in a segmentation checkpoint, in float32 and eval mode."""
    ck = load_checkpoint(path, "segmentation", map_location=map_location)
    model = FCHarDNet(ck["num_classes"])
    model.load_state_dict(ck["state_dict"])  # float16 exports are cast back on copy
    return model.eval()
