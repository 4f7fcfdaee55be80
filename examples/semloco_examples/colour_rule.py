"""A hand-written rule: walk slowly where the ground ahead looks green, fast where it is grey.

It reads only what the real robot has: the front camera's frame and its own odometry (for the
shared steering). It keeps no state and draws nothing, so it needs no seed.
"""

from __future__ import annotations

import numpy as np

from semloco.control.gait import GaitSelector, Skill
from semloco.policies import skill_action, steer


class ColourRule:
    """Speed from the colour of the lower half of the frame (the ground just ahead).

    Parameters
    ----------
    green_speed_mps : speed over vegetation (a frame whose green channel leads).
    grey_speed_mps : speed over grey ground (channels within ``grey_tolerance`` of each other).
    other_speed_mps : speed over anything else.
    grey_tolerance : largest channel spread (0–255) that still counts as grey.
    """

    needs_image = True
    image_size = (106, 60)  # a quarter of the camera's width and height is plenty for a mean colour

    def __init__(
        self,
        green_speed_mps: float = 0.6,
        grey_speed_mps: float = 1.2,
        other_speed_mps: float = 0.8,
        grey_tolerance: float = 12.0,
    ):
        self.green_speed_mps = float(green_speed_mps)
        self.grey_speed_mps = float(grey_speed_mps)
        self.other_speed_mps = float(other_speed_mps)
        self.grey_tolerance = float(grey_tolerance)
        self.selector = GaitSelector()

    def speed_mps(self, image: np.ndarray) -> float:
        """The rule: the mean colour of the frame's lower half decides."""
        r, g, b = image[image.shape[0] // 2 :].reshape(-1, 3).mean(axis=0)
        if g > r + 5 and g > b + 5:
            return self.green_speed_mps
        if max(r, g, b) - min(r, g, b) <= self.grey_tolerance:
            return self.grey_speed_mps
        return self.other_speed_mps

    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        speed = self.speed_mps(obs["image"])
        return skill_action(Skill(speed, steer(obs, info), self.selector.gait(speed)))

    def describe(self) -> dict:
        return {"spec": f"colour-rule:{self.green_speed_mps:g}/{self.grey_speed_mps:g}"}


def make(
    green_speed_mps: float = 0.6, grey_speed_mps: float = 1.2, other_speed_mps: float = 0.8
) -> ColourRule:
    """The factory a spec names: ``semloco_examples.colour_rule:make?green_speed_mps=0.5``."""
    return ColourRule(green_speed_mps, grey_speed_mps, other_speed_mps)
