"""What a real camera does to the light it is given: `ImagingConfig` and `CameraImaging`.

A renderer's frame is the scene's radiance, exact and sharp. A camera such as the A1's
RealSense adds, in order:

1. **auto-exposure**: a gain that follows the frame's mean brightness towards a target, a
   fraction of the way each frame (a bright patch after a dark one is first too bright);
2. **white balance**: the auto white balance's residual error, a tilt of blue against red;
3. **motion blur**: the ground streams down the image while the shutter is open; the streak
   is the ground's image speed at the policy's crop × the exposure time;
4. **sensor noise**: read noise of ``noise_sigma`` grey levels plus shot noise (its variance
   grows with the signal: at full scale it is twice the read noise's);
5. **compression**: JPEG at ``jpeg_quality``, as a streamed frame arrives.

The camera's intrinsics stay the model's (its field of view and size are not touched).
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np
from PIL import Image

EXPOSURE_TARGET = 0.42
"""Mean brightness (0…1) the auto-exposure aims for at 0 EV."""
EXPOSURE_RATE = 0.35
"""Fraction of the log-brightness error the auto-exposure corrects each frame."""
GAIN_RANGE = (0.4, 2.5)
"""The auto-exposure's gain limits."""
CROP_DISTANCE_M = 0.7
"""Ground distance at which the streak of motion blur is measured (the policy's crop)."""


@dataclass(frozen=True)
class ImagingConfig:
    """A camera's imaging settings (see the module docstring).

    Attributes
    ----------
    exposure_ev : offset of the auto-exposure's target, in stops.
    white_balance_shift : log(blue gain / red gain) left by the auto white balance.
    exposure_ms : exposure time (motion blur).
    noise_sigma : read noise, grey levels (0…255).
    jpeg_quality : 1…95 (None: no compression).
    camera_height_m, fovy_deg : the camera's height above the ground and its vertical field
        of view (the motion blur's geometry; the env gives its front camera's).
    """

    exposure_ev: float = 0.0
    white_balance_shift: float = 0.0
    exposure_ms: float = 4.0
    noise_sigma: float = 2.0
    jpeg_quality: int | None = 90
    camera_height_m: float = 0.33
    fovy_deg: float = 56.5

    def __post_init__(self):
        if not (math.isfinite(self.exposure_ev) and abs(self.exposure_ev) <= 3):
            raise ValueError(f"exposure_ev must be within ±3 stops, got {self.exposure_ev}")
        if not (math.isfinite(self.white_balance_shift) and abs(self.white_balance_shift) <= 1):
            raise ValueError(f"white_balance_shift must be within ±1, got {self.white_balance_shift}")
        if not 0 <= self.exposure_ms <= 100:
            raise ValueError(f"exposure_ms must be in [0, 100], got {self.exposure_ms}")
        if not 0 <= self.noise_sigma <= 50:
            raise ValueError(f"noise_sigma must be in [0, 50] grey levels, got {self.noise_sigma}")
        if not (0 < self.camera_height_m < 5 and 1 < self.fovy_deg < 179):
            raise ValueError(f"camera height {self.camera_height_m} m / fovy {self.fovy_deg}° out of range")
        if self.jpeg_quality is not None and not 1 <= self.jpeg_quality <= 95:
            raise ValueError(f"jpeg_quality must be in 1…95 (or None), got {self.jpeg_quality}")

    def blur_px(self, speed_mps: float, image_height_px: int) -> float:
        """Length of the motion streak at the crop: the ground's image speed there
        (f·h·v / d²) over the exposure."""
        focal = image_height_px / 2 / math.tan(math.radians(self.fovy_deg) / 2)
        return focal * self.camera_height_m * speed_mps / CROP_DISTANCE_M**2 * self.exposure_ms * 1e-3


class CameraImaging:
    """Applies `ImagingConfig` to frames, one after another (the auto-exposure has a memory).

    Parameters
    ----------
    config : the settings.
    rng : the noise's random stream (`reseed` replaces it, e.g. at an episode's reset).
    """

    def __init__(self, config: ImagingConfig, rng: np.random.Generator | None = None):
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._log_gain = 0.0
        self._noise: np.ndarray | None = None  # a field twice the frame's size, drawn once

    def reseed(self, rng: np.random.Generator) -> None:
        """A new noise stream, and the exposure back to its start (a new episode)."""
        self.rng, self._log_gain, self._noise = rng, 0.0, None

    def _noise_like(self, shape: tuple[int, ...]) -> np.ndarray:
        """Unit Gaussian noise of ``shape``: a random window of a field twice its size, drawn
        once per stream (a fresh draw per frame would cost more than the rest of the imaging)."""
        h, w, c = shape
        if self._noise is None or self._noise.shape[0] < 2 * h or self._noise.shape[1] < 2 * w:
            self._noise = self.rng.standard_normal((2 * h, 2 * w, c), dtype=np.float32)
        y, x = self.rng.integers(0, h), self.rng.integers(0, w)
        return self._noise[y : y + h, x : x + w]

    def settle(self, rgb: np.ndarray) -> None:
        """Set the exposure to where it would come to rest on a long view of ``rgb`` (a
        camera that has been looking at this scene for a while, not one just switched on)."""
        target = EXPOSURE_TARGET * 2.0**self.config.exposure_ev
        low, high = (math.log(g) for g in GAIN_RANGE)
        mean = max(float(rgb.mean()) / 255.0, 1e-3)
        self._log_gain = min(max(math.log(target / mean), low), high)

    def still(self, rgb: np.ndarray) -> np.ndarray:
        """The frame a camera standing at this view delivers once its exposure has settled on
        it (`settle`, then `apply` at rest)."""
        self.settle(rgb)
        return self.apply(rgb)

    def apply(self, rgb: np.ndarray, speed_mps: float = 0.0) -> np.ndarray:
        """The frame the camera delivers for the rendered ``rgb`` ((H, W, 3) uint8), taken
        while it moves at ``speed_mps``."""
        c = self.config
        img = rgb.astype(np.float32) / 255.0
        img = self._expose(img)
        tilt = math.exp(c.white_balance_shift / 2)
        img *= np.array([1 / tilt, 1.0, tilt], np.float32)
        img = _streak(img, c.blur_px(speed_mps, rgb.shape[0]))
        read = c.noise_sigma / 255.0
        sigma = np.sqrt(read**2 * (1 + np.clip(img, 0, 1)))  # shot noise: variance ∝ signal
        img = img + sigma * self._noise_like(img.shape)
        out = (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)
        return out if c.jpeg_quality is None else _jpeg(out, c.jpeg_quality)

    def _expose(self, img: np.ndarray) -> np.ndarray:
        target = EXPOSURE_TARGET * 2.0**self.config.exposure_ev
        mean = float(img.mean()) * math.exp(self._log_gain)
        error = math.log(target / max(mean, 1e-3))
        low, high = (math.log(g) for g in GAIN_RANGE)
        self._log_gain = min(max(self._log_gain + EXPOSURE_RATE * error, low), high)
        return img * math.exp(self._log_gain)


def _streak(img: np.ndarray, length_px: float) -> np.ndarray:
    """A vertical box blur of ``length_px`` (fractional lengths weight the last tap)."""
    if length_px < 0.5:
        return img
    taps = math.floor(length_px)
    weights = np.ones(taps + 1, np.float32)
    weights[-1] = length_px - taps
    weights /= weights.sum()
    out = img * weights[0]
    for k in range(1, taps + 1):
        if weights[k]:
            out[k:] += img[:-k] * weights[k]  # the ground streams down: row r sees rows above it
            out[:k] += img[:1] * weights[k]
    return out


def _jpeg(rgb: np.ndarray, quality: int) -> np.ndarray:
    buffer = io.BytesIO()
    Image.fromarray(rgb).save(buffer, format="JPEG", quality=int(quality))
    buffer.seek(0)
    return np.array(Image.open(buffer).convert("RGB"), dtype=np.uint8)
