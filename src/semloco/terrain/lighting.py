"""A `WorldLook` in a terrain world's MuJoCo model: sky, sun, ambient light, haze, shadows and
the shine of wet ground (`semloco.terrain.appearance`; None: the plain look)."""

from __future__ import annotations

import mujoco
import numpy as np

from semloco.robot.a1 import STAND_HEIGHT_M
from semloco.terrain.appearance import WorldLook

# A directional light's shadow map is an orthographic box looking along the light from its
# position (its half size the model's extent × shadowclip; what lies behind the position
# casts nothing), so the sun rides with the trunk, up-sun of the ground the camera sees.
SUN_AHEAD_M = 1.5
"""How far ahead of the trunk the sun's shadow box is centred (the camera's crop is 0.5 to 0.9 m
ahead; the robot's own shadow falls within a metre or two of it)."""
SUN_BACK_M = 4.0
"""How far up-sun of that centre the light sits: above and before every shadow caster."""
SHADOW_CLIP = 5.0
"""``visual/map/shadowclip``: with the model's extent of 1 m, a shadow box 10 m across."""
SHADOW_SIZE_PX = 2048
"""``visual/quality/shadowsize``: 10 m over 2048 texels, 5 mm each (a leg's shadow is sharp)."""


def add_sky(spec: mujoco.MjSpec, look: WorldLook | None) -> None:
    """The skybox: the plain look's pale blue gradient, or the look's sky."""
    zenith, horizon = ((0.55, 0.7, 0.9), (0.95, 0.97, 1.0)) if look is None else look.sky_rgb
    spec.add_texture(
        name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=list(zenith), rgb2=list(horizon), width=64, height=64,
    )  # fmt: skip


def add_lights(spec: mujoco.MjSpec, look: WorldLook | None, trunk_body: str) -> None:
    """The scene's light: the plain look's fixed sun and camera head-light, or the look's sun
    riding with the trunk (for its shadow box), its ambient sky light and its haze."""
    vis = spec.visual
    if look is None:
        vis.quality.shadowsize = 0
        vis.headlight.ambient = [0.35, 0.35, 0.35]
        vis.headlight.diffuse = [0.4, 0.4, 0.4]
        spec.worldbody.add_light(
            name="sun", pos=[0, 0, 10], dir=[0.3, 0.2, -1], castshadow=0,
            type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, diffuse=[0.7, 0.7, 0.7],
        )  # fmt: skip
        return
    _sky_light_and_haze(spec, look)
    vis.quality.shadowsize = SHADOW_SIZE_PX if look.shadow_maps else 0
    vis.map.shadowclip = SHADOW_CLIP
    centre = np.array([SUN_AHEAD_M, 0.0, -STAND_HEIGHT_M])  # on the ground ahead of the trunk
    spec.body(trunk_body).add_light(
        name="sun", pos=list(centre - SUN_BACK_M * look.sun_dir), dir=list(look.sun_dir),
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACK, type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        castshadow=look.shadow_maps, diffuse=list(look.sun_rgb), specular=list(0.3 * look.sun_rgb),
    )  # fmt: skip


def add_static_lights(spec: mujoco.MjSpec, look: WorldLook) -> None:
    """The look's sun fixed in the world (no shadow maps), its ambient sky light and its haze,
    for a scene without a robot to ride on (the off-road driving dataset's)."""
    _sky_light_and_haze(spec, look)
    spec.visual.quality.shadowsize = 0
    spec.worldbody.add_light(
        name="sun", pos=[0, 0, 30], dir=list(look.sun_dir), castshadow=0,
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, diffuse=list(look.sun_rgb),
        specular=list(0.3 * look.sun_rgb),
    )  # fmt: skip


def _sky_light_and_haze(spec: mujoco.MjSpec, look: WorldLook) -> None:
    """Ambient light from the sky (bluish, no lamp on the camera: the sun alone shades) and
    MuJoCo's fog in the horizon's colour (set ``spec.stat.extent`` first: fog distances are in
    its units)."""
    vis, extent_m = spec.visual, float(spec.stat.extent)
    zenith, horizon = look.sky_rgb
    vis.headlight.ambient = list(look.ambient * zenith / zenith.max())
    vis.headlight.diffuse = [0.0, 0.0, 0.0]
    vis.headlight.specular = [0.0, 0.0, 0.0]
    vis.map.fogstart = 0.15 * look.fog_end_m / extent_m
    vis.map.fogend = look.fog_end_m / extent_m
    vis.rgba.fog = [*horizon, 1.0]
    vis.rgba.haze = [*horizon, 1.0]


def paint_materials(m: mujoco.MjModel, material_ids: np.ndarray, look: WorldLook | None) -> None:
    """Wet variants shine: a higher specular and shininess than the dry ground's, which keeps
    those its material was made with (`semloco.terrain.world.add_class_materials`).

    ``material_ids`` is (classes, variants) of the class materials' ids."""
    if look is None:
        return
    for v in range(material_ids.shape[1]):
        if look.mood_of_variant(v) == "wet":
            m.mat_specular[material_ids[:, v]] = 0.35
            m.mat_shininess[material_ids[:, v]] = 0.7
