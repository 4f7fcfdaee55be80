"""Perception: FCHarDNet-70 (the semantic embedding), the speed head and the learned `SpeedPolicy`."""

from semloco.perception.checkpoint import CheckpointError
from semloco.perception.fchardnet import FCHarDNet, HarDBlock
from semloco.perception.policy import EMBEDDINGS, SpeedPolicy
from semloco.perception.speed_head import SpeedHead, region_speed, trapezoid_mask

__all__ = [
    "EMBEDDINGS",
    "CheckpointError",
    "FCHarDNet",
    "HarDBlock",
    "SpeedHead",
    "SpeedPolicy",
    "region_speed",
    "trapezoid_mask",
]
