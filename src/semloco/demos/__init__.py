"""Demonstrations: the on-disk format, the scripted demonstrator, teleoperation, collection."""

from semloco.demos.dataset import (
    FORMAT_VERSION,
    DatasetError,
    DemoDataset,
    DemoWriter,
    Frame,
    dataset_info,
)
from semloco.demos.demonstrator import DemonstratorConfig, ScriptedDemonstrator

__all__ = [
    "FORMAT_VERSION",
    "DatasetError",
    "DemoDataset",
    "DemoWriter",
    "DemonstratorConfig",
    "Frame",
    "ScriptedDemonstrator",
    "dataset_info",
]
