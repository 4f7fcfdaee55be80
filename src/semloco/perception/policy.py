"""`SpeedPolicy`: camera image → speed map → commanded forward speed (the paper's speed policy).

Three embedding kinds feed the per-pixel `SpeedHead` (the paper's ablation):

- ``hidden``: the frozen 48-channel last hidden layer of a pre-trained FCHarDNet;
- ``class-label``: one-hot of the frozen network's predicted RUGD class per pixel (25 channels);
- ``scratch``: an FCHarDNet trained end to end on the demonstrations, from random weights.

The command is the speed map's mean over the trapezoid region, clipped to [0.5, 2] m/s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F  # noqa: N812

from semloco.control.gait import SPEED_CLIP_MPS
from semloco.perception.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from semloco.perception.fchardnet import FCHarDNet, to_input
from semloco.perception.heap import HeapTrimmer
from semloco.perception.speed_head import SpeedHead, trapezoid_mask
from semloco.terrain.rugd import NUM_RUGD_CLASSES

EMBEDDINGS = ("hidden", "class-label", "scratch")


def feature_channels(embedding: str) -> int:
    return NUM_RUGD_CLASSES if embedding == "class-label" else FCHarDNet.EMBEDDING_CHANNELS


def region_mask_for(
    image_hw: tuple[int, int], crop_top_frac: float, feature_hw: tuple[int, int]
) -> np.ndarray:
    """The speed region on a feature grid: the full-image trapezoid, cropped like the input
    (top ``crop_top_frac`` of the rows dropped), sampled at the feature cells' centres."""
    H, W = image_hw
    full = trapezoid_mask(H, W)[round(crop_top_frac * H) :]
    h, w = feature_hw
    ys = ((np.arange(h) + 0.5) * full.shape[0] / h).astype(int)
    xs = ((np.arange(w) + 0.5) * full.shape[1] / w).astype(int)
    mask = full[np.ix_(ys, xs)]
    if not mask.any():
        raise ValueError(f"speed region is empty on a {feature_hw} feature grid")
    return mask


class SpeedPolicy(nn.Module):
    """Callable ``policy(image_uint8_hxwx3) -> speed_mps``; `speed_map` for pictures.

    Parameters
    ----------
    backbone : the FCHarDNet (frozen for ``hidden`` / ``class-label``).
    head : the per-pixel speed head.
    embedding : one of `EMBEDDINGS`.
    image_size : (width, height) the policy expects.
    input_scale, crop_top_frac : the input is the image with its top ``crop_top_frac`` of rows
        dropped, resized by ``input_scale`` (the CPU-size scratch model trains on the bottom
        half at half resolution; the frozen kinds see the whole image at full size).
    """

    def __init__(
        self,
        backbone: FCHarDNet,
        head: SpeedHead,
        embedding: str,
        image_size: tuple[int, int] = (424, 240),
        input_scale: float = 1.0,
        crop_top_frac: float = 0.0,
    ):
        super().__init__()
        if embedding not in EMBEDDINGS:
            raise ValueError(f"embedding must be one of {EMBEDDINGS}, got {embedding!r}")
        self.backbone, self.head, self.embedding = backbone, head, embedding
        self.image_size = tuple(int(v) for v in image_size)
        self.input_scale, self.crop_top_frac = float(input_scale), float(crop_top_frac)
        self._mask: torch.Tensor | None = None
        # one frame per skill period inside a simulation loop grows glibc's heap (see heap.py)
        self._heap = HeapTrimmer(every=25)

    # --- features -------------------------------------------------------------------------------
    def prepare(self, images: torch.Tensor) -> torch.Tensor:
        """uint8 (N, H, W, 3) → the network input (cropped, scaled, normalised)."""
        w, h = self.image_size
        if images.ndim != 4 or tuple(images.shape[1:]) != (h, w, 3) or images.dtype != torch.uint8:
            raise ValueError(
                f"SpeedPolicy expects uint8 images of shape ({h}, {w}, 3), got "
                f"{images.dtype} {tuple(images.shape[1:]) if images.ndim == 4 else tuple(images.shape)}"
            )
        x = to_input(images[:, round(self.crop_top_frac * h) :])
        if self.input_scale != 1.0:
            x = F.interpolate(x, scale_factor=self.input_scale, mode="bilinear", align_corners=False)
        return x

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """Network input → (N, C, h, w) features the head reads."""
        emb = self.backbone.embed(x)
        if self.embedding == "class-label":
            labels = self.backbone.classifier(emb).argmax(1)
            return F.one_hot(labels, NUM_RUGD_CLASSES).permute(0, 3, 1, 2).float()
        return emb

    def region_mask(self, feature_hw: tuple[int, int]) -> torch.Tensor:
        if self._mask is None or tuple(self._mask.shape) != tuple(feature_hw):
            w, h = self.image_size
            self._mask = torch.from_numpy(region_mask_for((h, w), self.crop_top_frac, feature_hw))
        return self._mask

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """uint8 (N, H, W, 3) → (speed map (N, h, w), unclipped region mean (N,))."""
        dev = next(self.head.parameters()).device
        speed_map = self.head(self.features(self.prepare(images).to(dev)))
        mask = self.region_mask(tuple(speed_map.shape[1:])).to(dev)
        return speed_map, speed_map[:, mask].mean(1)

    # --- use ------------------------------------------------------------------------------------
    @torch.inference_mode()
    def speed_map(self, images: np.ndarray) -> np.ndarray:
        """(N, H, W, 3) or (H, W, 3) uint8 → (N, h, w) or (h, w) speed maps (m/s, float32)."""
        self.eval()
        arr = np.asarray(images)
        single = arr.ndim == 3
        maps, _ = self(torch.from_numpy(arr[None] if single else arr))
        maps = maps.float().cpu().numpy()
        return maps[0] if single else maps

    @torch.inference_mode()
    def predict(self, images: np.ndarray, batch: int = 16) -> np.ndarray:
        """(N, H, W, 3) uint8 → (N,) commanded speeds (clipped to [0.5, 2] m/s)."""
        self.eval()
        out = []
        for i in range(0, len(images), batch):
            _, s = self(torch.from_numpy(np.ascontiguousarray(images[i : i + batch])))
            out.append(s.float().cpu().numpy())
        return np.clip(np.concatenate(out), *SPEED_CLIP_MPS)

    def __call__(self, image: np.ndarray):  # type: ignore[override]
        if isinstance(image, torch.Tensor):
            return super().__call__(image)
        speed = float(self.predict(np.asarray(image)[None])[0])
        self._heap.tick()
        return speed

    # --- files ----------------------------------------------------------------------------------
    def save(self, path: Path | str, **extra) -> Path:
        return save_checkpoint(
            path,
            "speed-policy",
            {
                "embedding": self.embedding,
                "image_size": list(self.image_size),
                "input_scale": self.input_scale,
                "crop_top_frac": self.crop_top_frac,
                "num_classes": self.backbone.classifier.out_channels,
                "backbone": self.backbone.state_dict(),
                "head": self.head.state_dict(),
                **extra,
            },
        )

    @classmethod
    def from_checkpoint(cls, path: Path | str, device: str = "cpu") -> SpeedPolicy:
        """Load a ``speed-policy`` checkpoint written by `semloco train` (or `save`)."""
        ck = load_checkpoint(path, "speed-policy", map_location=device)
        try:
            backbone = FCHarDNet(ck["num_classes"])
            backbone.load_state_dict(ck["backbone"])
            head = SpeedHead(feature_channels(ck["embedding"]))
            head.load_state_dict(ck["head"])
        except (KeyError, RuntimeError, ValueError) as err:
            raise CheckpointError(f"{path}: speed-policy checkpoint does not load ({err})") from err
        policy = cls(
            backbone, head, ck["embedding"], tuple(ck["image_size"]), ck["input_scale"], ck["crop_top_frac"]
        )
        policy.meta = {k: ck[k] for k in ("metrics", "history", "config", "segmentation") if k in ck}
        return policy.to(device).eval()
