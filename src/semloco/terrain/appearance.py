"""How a terrain world looks to the camera: `WorldLook`, one drawn look of sun, sky, haze and
surface moods (`semloco.terrain.lighting` puts it into a world's MuJoCo model).

A look changes images only: lights, sky, fog, shadows, trees, materials and textures. It touches no
geom that collides, no height, friction or layer, so a world walks the same under every look
(tests/test_appearance.py steps three looks side by side and compares the states bit for bit).

The look is drawn from a range of looks by `semloco.envs.looks` (``envs/appearance.toml``);
`None` stands for the plain look every result before the ranges was made with: one light
from above, a camera head-light, no shadows, no fog.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from semloco.terrain.texture import MOODS

_WAVELENGTHS_NM = np.array([610.0, 550.0, 465.0])  # the R, G and B a camera sensor peaks at
_PLANCK_C2_NM_K = 1.4388e7  # second radiation constant, nm·K


def temperature_rgb(kelvin: float) -> np.ndarray:
    """The RGB of a black body at ``kelvin``, from Planck's law at the three wavelengths,
    normalised so that 6500 K is white and the brightest channel is 1."""

    def radiance(t: float) -> np.ndarray:
        return _WAVELENGTHS_NM**-5 / np.expm1(_PLANCK_C2_NM_K / (_WAVELENGTHS_NM * t))

    rgb = radiance(kelvin) / radiance(6500.0)
    return rgb / rgb.max()


@dataclass(frozen=True)
class WorldLook:
    """One look of a world (all that `semloco.envs.looks.draw_look` draws for the scene).

    Attributes
    ----------
    sun_elevation_deg, sun_azimuth_deg : where the sun stands (azimuth from the world's +x,
        the trail's walking direction, counter-clockwise).
    sun_temperature_k : the sun's colour temperature.
    sun_intensity : its diffuse strength (MuJoCo light units, 0…1).
    ambient : the sky's light on every surface, shadowed or not (0…1).
    fog_end_m : distance at which the scene has faded wholly into the haze.
    moods : texture moods (`semloco.terrain.texture.MOODS`) the class variants cycle through.
    hue_shifts_deg : per class (by index, cycling) a turn of its palette's hue.
    trees_per_10m : trees beside a trail per 10 m, both sides (`semloco.terrain.scenery`;
        shadow casters, never in the robot's way; fields have none).
    seam_patches_per_m : where two classes meet, patches of each over the other per metre of
        seam (`semloco.terrain.seams`; 0: a hard seam).
    shadow_maps : MuJoCo's shadow maps (the robot's and the trees' exact shadows; a CPU
        renderer draws a frame several times slower); False: the trees' shadows as shades.
    """

    sun_elevation_deg: float
    sun_azimuth_deg: float
    sun_temperature_k: float
    sun_intensity: float
    ambient: float
    fog_end_m: float
    moods: tuple[str, ...]
    hue_shifts_deg: tuple[float, ...] = (0.0,)
    trees_per_10m: float = 0.0
    seam_patches_per_m: float = 0.0
    shadow_maps: bool = False

    def __post_init__(self):
        if not 0.0 < self.sun_elevation_deg <= 90.0:
            raise ValueError(f"sun_elevation_deg must be in (0, 90], got {self.sun_elevation_deg}")
        if not 1000.0 <= self.sun_temperature_k <= 20000.0:
            raise ValueError(f"sun_temperature_k must be in [1000, 20000], got {self.sun_temperature_k}")
        for name in ("sun_intensity", "ambient"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        if not self.fog_end_m > 1.0:
            raise ValueError(f"fog_end_m must be above 1 m, got {self.fog_end_m}")
        unknown = sorted(set(self.moods) - set(MOODS))
        if not self.moods or unknown:
            raise ValueError(f"moods must name some of {sorted(MOODS)}, got {list(self.moods)}")
        if not 0.0 <= self.trees_per_10m <= 5.0:
            raise ValueError(f"trees_per_10m must be in [0, 5], got {self.trees_per_10m}")
        if not 0.0 <= self.seam_patches_per_m <= 40.0:
            raise ValueError(f"seam_patches_per_m must be in [0, 40], got {self.seam_patches_per_m}")
        if not self.hue_shifts_deg:
            raise ValueError("hue_shifts_deg needs at least one value")

    @property
    def sun_dir(self) -> np.ndarray:
        """The direction the sunlight travels (unit vector, pointing down)."""
        el, az = np.radians(self.sun_elevation_deg), np.radians(self.sun_azimuth_deg)
        towards_sun = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        return -towards_sun

    @property
    def sun_rgb(self) -> np.ndarray:
        return self.sun_intensity * temperature_rgb(self.sun_temperature_k)

    @property
    def sky_rgb(self) -> tuple[np.ndarray, np.ndarray]:
        """(zenith, horizon) colours of the sky: blue overhead, paler towards the horizon, both
        greyer with haze and tinted by the sun."""
        haze = float(np.clip(12.0 / self.fog_end_m, 0.0, 1.0))  # 0.2 at 60 m, 1 at 12 m
        tint = temperature_rgb(self.sun_temperature_k)
        zenith = (1 - haze) * np.array([0.38, 0.58, 0.9]) + haze * np.array([0.72, 0.74, 0.78])
        horizon = (1 - haze) * np.array([0.82, 0.88, 0.96]) + haze * np.array([0.86, 0.86, 0.86])
        return np.clip(zenith * (0.75 + 0.25 * tint), 0, 1), np.clip(horizon * (0.8 + 0.2 * tint), 0, 1)

    def mood_of_variant(self, variant: int) -> str:
        return self.moods[variant % len(self.moods)]

    def hue_of_class(self, class_index: int) -> float:
        return self.hue_shifts_deg[class_index % len(self.hue_shifts_deg)]
