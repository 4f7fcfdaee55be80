"""Training: behaviour cloning of the speed policy and segmentation pre-training.

``bc`` holds the behaviour-cloning loop and its `TrainConfig`, ``features`` the region-feature
caches it trains on, ``checkpoints`` the per-epoch checkpoints and resuming, ``evaluation`` the
per-segment R² on a demonstration folder, ``pretrain_segmentation`` the segmentation network's
pre-training, ``logs`` the per-epoch metrics logs. The networks themselves live in
`semloco.perception`; evaluations that walk an env live in `semloco.bench`.
"""

from semloco.training.bc import TrainConfig, initial_policy, train_speed_policy
from semloco.training.evaluation import r_squared, segment_r2
from semloco.training.features import cache_region_features
from semloco.training.pretrain_segmentation import PretrainConfig, export_segmentation, pretrain

__all__ = [
    "PretrainConfig",
    "TrainConfig",
    "cache_region_features",
    "export_segmentation",
    "initial_policy",
    "pretrain",
    "r_squared",
    "segment_r2",
    "train_speed_policy",
]
