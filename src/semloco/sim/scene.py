"""Build a MuJoCo scene around the A1 model: ground, optional ramp, friction, payload.

The richer terrain world (textured classes, trails) lives in `semloco.terrain`; this module
gives the controller's test scenes: flat ground or a ramp up and down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from semloco.robot import a1
from semloco.robot.a1 import GROUND_PRIORITY
from semloco.robot.model_check import load_robot_spec

# GROUND_PRIORITY and load_robot_spec belong to the robot layer; still importable from here
__all__ = ["GROUND_PRIORITY", "WalkSceneSpec", "build_walk_scene", "load_robot_spec"]


@dataclass(frozen=True)
class WalkSceneSpec:
    """A test scene for the walking controller.

    Attributes
    ----------
    model_path : A1 MJCF (default: the one shipped in ``assets/a1``).
    slope_deg : ramp angle; 0 gives flat ground, otherwise a ramp up then down starting
        ``ramp_start_m`` ahead of the robot.
    ramp_length_m, plateau_length_m : length of each ramp and of the flat top between them.
    friction : sliding friction coefficient of the ground (and of the ramp).
    payload_kg : extra mass fixed on top of the trunk (unknown to the controller).
    """

    model_path: Path | None = None
    slope_deg: float = 0.0
    ramp_start_m: float = 1.0
    ramp_length_m: float = 3.0
    plateau_length_m: float = 1.5
    friction: float = 0.8
    payload_kg: float = 0.0

    def __post_init__(self):
        if not math.isfinite(self.slope_deg) or abs(self.slope_deg) >= 30.0:
            raise ValueError(f"slope_deg must be finite and within ±30°, got {self.slope_deg}")
        if not (math.isfinite(self.friction) and self.friction > 0.0):
            raise ValueError(f"friction must be a positive number, got {self.friction}")
        if not (math.isfinite(self.payload_kg) and 0.0 <= self.payload_kg <= 10.0):
            raise ValueError(f"payload_kg must be within [0, 10] kg, got {self.payload_kg}")


def _add_ramp(spec: mujoco.MjSpec, ws: WalkSceneSpec) -> None:
    """Up-ramp, plateau and down-ramp as thin boxes whose top faces meet edge to edge."""
    theta = math.radians(ws.slope_deg)
    half_t = 0.05  # box half thickness
    rise = ws.ramp_length_m * math.sin(theta)
    run = ws.ramp_length_m * math.cos(theta)
    x0 = ws.ramp_start_m
    world = spec.worldbody

    def ramp_box(name: str, x_start: float, z_start: float, pitch: float) -> None:
        # centre of the top face's mid-line, then down by the half-thickness along the normal
        cx = x_start + 0.5 * run
        cz = z_start + 0.5 * rise * (1 if pitch < 0 else -1)
        normal = np.array([math.sin(pitch), 0.0, math.cos(pitch)])
        centre = np.array([cx, 0.0, cz]) - half_t * normal
        q = np.zeros(4)
        mujoco.mju_axisAngle2Quat(q, np.array([0.0, 1.0, 0.0]), pitch)
        world.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * ws.ramp_length_m, 2.0, half_t],
            pos=centre,
            quat=q,
            friction=[ws.friction, 0.02, 0.01],
            priority=GROUND_PRIORITY,
            rgba=[0.55, 0.5, 0.45, 1],
        )

    ramp_box("ramp_up", x0, 0.0, -theta)
    plateau_c = [x0 + run + 0.5 * ws.plateau_length_m, 0.0, rise - half_t]
    world.add_geom(
        name="ramp_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.5 * ws.plateau_length_m, 2.0, half_t],
        pos=plateau_c,
        friction=[ws.friction, 0.02, 0.01],
        priority=GROUND_PRIORITY,
        rgba=[0.5, 0.5, 0.45, 1],
    )
    ramp_box("ramp_down", x0 + run + ws.plateau_length_m, rise, theta)


def build_walk_scene(ws: WalkSceneSpec) -> mujoco.MjModel:
    """Compile the A1 on flat ground (or a ramp), with a light, for headless walking."""
    spec = load_robot_spec(ws.model_path)
    spec.modelname = "a1_walk_scene"
    world = spec.worldbody
    world.add_light(
        name="sun", pos=[0, 0, 5], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=0
    )
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        friction=[ws.friction, 0.02, 0.01],
        priority=GROUND_PRIORITY,
        rgba=[0.6, 0.6, 0.6, 1],
    )
    if ws.slope_deg != 0.0:
        _add_ramp(spec, ws)
    if ws.payload_kg > 0.0:
        payload = spec.body(a1.TRUNK_BODY).add_body(name="payload", pos=[0.0, 0.0, 0.07])
        payload.explicitinertial = True
        payload.mass = ws.payload_kg
        payload.ipos = [0.0, 0.0, 0.0]
        side = 0.08
        payload.inertia = [ws.payload_kg * side**2 / 6.0] * 3
    return spec.compile()
