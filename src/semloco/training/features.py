"""What behaviour cloning trains on: cached region features (frozen kinds) or images (scratch).

For the frozen kinds (``hidden``, ``class-label``) the backbone runs once per frame and only the
features inside the speed region are kept, in a cache next to the demonstrations, so an epoch
costs a few milliseconds of head training. ``scratch`` trains on the images themselves.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from semloco.demos.dataset import DemoDataset
from semloco.perception.policy import SpeedPolicy
from semloco.terrain.rugd import NUM_RUGD_CLASSES


@dataclass(frozen=True)
class BcTensors:
    """Inputs and commanded speeds of one run.

    Attributes
    ----------
    train_x, train_y : (N, P, C) float16 region features (frozen kinds) or (N, H, W, 3) uint8
        images (``scratch``), and (N,) float32 commands (m/s).
    val_x, val_y : the same for the validation demonstrations; None without them.
    """

    train_x: torch.Tensor
    train_y: torch.Tensor
    val_x: torch.Tensor | None = None
    val_y: torch.Tensor | None = None


def file_digest(path: Path) -> str:
    """First 12 hex digits of the file's SHA-1 (names a feature cache after its checkpoint)."""
    h = hashlib.sha1()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:12]


def subsample(n: int, max_frames: int | None) -> np.ndarray:
    """Indices of at most ``max_frames`` of ``n`` frames, evenly spread (all when None)."""
    if max_frames is None or max_frames >= n:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max_frames).round().astype(int))


@torch.inference_mode()
def cache_region_features(
    demos: Path | str,
    policy: SpeedPolicy,
    segmentation: Path,
    cache_dir: Path | None = None,
    progress: bool = True,
    batch: int = 16,
) -> tuple[np.ndarray, np.ndarray]:
    """(N, P, C) float16 features of the P region pixels of every frame, and (N,) commands.

    The backbone's hidden features are cached in ``cache_dir`` (default ``DEMOS/cache``) as
    ``hidden-<checkpoint digest>.npz``; a cache with another frame count is rebuilt. The
    ``class-label`` features are derived from that cache (the classifier is a 1×1 convolution
    on the same pixels), so both frozen kinds share one pass of the backbone.
    """
    ds = DemoDataset(demos)
    cache_dir = Path(cache_dir) if cache_dir else ds.root / "cache"
    cache = cache_dir / f"hidden-{file_digest(Path(segmentation))}.npz"
    features = speed = None
    if cache.exists():
        with np.load(cache) as z:
            if len(z["speed"]) == len(ds):
                features, speed = z["features"], z["speed"]
    if features is None:
        features, speed = _embed_regions(ds, policy, progress, batch)
        cache_dir.mkdir(parents=True, exist_ok=True)
        tmp = cache.with_name(cache.name + ".tmp.npz")
        np.savez(tmp, features=features, speed=speed)
        tmp.replace(cache)
    if policy.embedding == "class-label":
        conv = policy.backbone.classifier
        w, b = conv.weight[:, :, 0, 0].detach().cpu().numpy(), conv.bias.detach().cpu().numpy()
        labels = np.concatenate(
            [(f.astype(np.float32) @ w.T + b).argmax(-1) for f in np.array_split(features, 64)]
        )
        features = np.eye(NUM_RUGD_CLASSES, dtype=np.float16)[labels]
    return features, speed


def _embed_regions(
    ds: DemoDataset, policy: SpeedPolicy, progress: bool, batch: int
) -> tuple[np.ndarray, np.ndarray]:
    """One pass of the backbone over ``ds``: (N, P, C) float16 region features, (N,) commands."""
    from tqdm import tqdm

    policy.eval()
    feats, speeds = [], []
    bar = tqdm(total=len(ds), desc="embed", unit="frame", disable=not progress)
    dev = next(policy.head.parameters()).device
    for chunk in ds.chunks(images=True):
        images = chunk.arrays["image"]
        for i in range(0, len(images), batch):
            x = policy.prepare(torch.from_numpy(images[i : i + batch])).to(dev)
            f = policy.backbone.embed(x)
            mask = policy.region_mask(tuple(f.shape[2:])).to(dev)
            feats.append(f[:, :, mask].permute(0, 2, 1).half().cpu().numpy())
            bar.update(len(x))
        speeds.append(chunk.arrays["speed_cmd_mps"])
    bar.close()
    return np.concatenate(feats), np.concatenate(speeds).astype(np.float32)


def load_images(demos: Path | str, keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Images and commands of the frames ``keep`` (all by default)."""
    data = DemoDataset(demos).select(keep)
    return data["image"], data["speed_cmd_mps"].astype(np.float32)


def training_inputs(
    policy: SpeedPolicy,
    demos: Path | str,
    val_demos: Path | str | None = None,
    *,
    segmentation: Path | None,
    max_frames: int | None,
    cache_dir: Path | str | None = None,
    progress: bool = True,
) -> BcTensors:
    """The tensors ``policy`` trains on: at most ``max_frames`` training frames (evenly
    spread) and every validation frame, as cached region features or, for ``scratch``, images."""
    if policy.embedding != "scratch":
        train_x, train_y = cache_region_features(demos, policy, segmentation, cache_dir, progress)
        keep = subsample(len(train_y), max_frames)
        train_x, train_y = torch.from_numpy(train_x[keep]), torch.from_numpy(train_y[keep])
        if not val_demos:
            return BcTensors(train_x, train_y)
        vx, vy = cache_region_features(val_demos, policy, segmentation, cache_dir, progress)
    else:
        train_x, train_y = load_images(demos, subsample(len(DemoDataset(demos)), max_frames))
        train_x, train_y = torch.from_numpy(train_x), torch.from_numpy(train_y)
        if not val_demos:
            return BcTensors(train_x, train_y)
        vx, vy = load_images(val_demos)
    return BcTensors(train_x, train_y, torch.from_numpy(vx), torch.from_numpy(vy))
