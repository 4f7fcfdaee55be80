"""Perception: the FCHarDNet-70 segmentation network (semantic embedding for the speed policy)."""

from semloco.perception.fchardnet import FCHarDNet, HarDBlock

__all__ = ["FCHarDNet", "HarDBlock"]
