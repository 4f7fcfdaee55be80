"""A torch model as a policy: a small convolutional network maps the frame to a speed.

The network here is built from a seed and not trained (a researcher would load their own
weights in ``make``); the point is the wrapping: frames to a tensor, no gradients, the speed
clipped to the range the robot may walk, and the paper's gait for that speed.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from semloco.control.gait import GaitSelector, Skill
from semloco.policies import skill_action, steer


class TinySpeedNet(nn.Module):
    """Frame (3, 48, 80) → speed (m/s) in [low, high] by a sigmoid."""

    def __init__(self, low_mps: float = 0.5, high_mps: float = 1.5):
        super().__init__()
        self.low_mps, self.high_mps = low_mps, high_mps
        self.features = nn.Sequential(
            nn.Conv2d(3, 8, 5, stride=2), nn.ReLU(), nn.Conv2d(8, 16, 5, stride=2), nn.ReLU(),
            nn.AdaptiveAvgPool2d(1), nn.Flatten(),
        )  # fmt: skip
        self.head = nn.Linear(16, 1)

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        unit = torch.sigmoid(self.head(self.features(frames)))[:, 0]
        return self.low_mps + (self.high_mps - self.low_mps) * unit


class TorchSpeedPolicy:
    """A `TinySpeedNet` (or any module of frames → speeds) as a skill policy."""

    needs_image = True
    image_size = (80, 48)

    def __init__(self, model: nn.Module, device: str = "cpu"):
        self.model = model.to(device).eval()
        self.device = device
        self.selector = GaitSelector()

    @torch.no_grad()
    def speed_mps(self, image: np.ndarray) -> float:
        frame = torch.from_numpy(np.ascontiguousarray(image)).to(self.device)
        frame = frame.permute(2, 0, 1).float().div(255.0)[None]
        return float(self.model(frame)[0])

    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        speed = self.speed_mps(obs["image"])
        return skill_action(Skill(speed, steer(obs, info), self.selector.gait(speed)))


def make(seed: int = 0, device: str = "cpu", weights: str = "") -> TorchSpeedPolicy:
    """The factory a spec names: ``semloco_examples.torch_model:make?weights=path.pt``.

    ``weights``: a ``state_dict`` saved by ``torch.save`` (read with ``weights_only=True``, so
    a file cannot run code); empty: the network as the seed initialises it.
    """
    with torch.random.fork_rng(devices=[]):  # the caller's own torch stream is left as it was
        torch.manual_seed(seed)
        model = TinySpeedNet()
    if weights:
        model.load_state_dict(torch.load(weights, map_location="cpu", weights_only=True))
    return TorchSpeedPolicy(model, device)
