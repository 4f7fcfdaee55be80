"""The env ids and their registration with Gymnasium, by string entry point.

Registering imports no env module (they load MuJoCo): ``import semloco`` registers the ids,
and Gymnasium imports `semloco.envs.make_terrain_env` only when ``gym.make`` builds one.
"""

from __future__ import annotations

ENV_IDS = ("semloco/A1Terrain-v0", "semloco/A1TerrainMotor-v0", "semloco/A1Field-v0")

ENTRY_POINT = "semloco.envs:make_terrain_env"
FIELD_ENTRY_POINT = "semloco.envs:make_field_env"


def register_envs() -> None:
    """Register the env ids with Gymnasium (idempotent)."""
    import gymnasium

    registry = gymnasium.envs.registration.registry
    if "semloco/A1Terrain-v0" not in registry:
        gymnasium.register(id="semloco/A1Terrain-v0", entry_point=ENTRY_POINT)
    if "semloco/A1TerrainMotor-v0" not in registry:
        gymnasium.register(
            id="semloco/A1TerrainMotor-v0", entry_point=ENTRY_POINT, kwargs={"action_mode": "motor"}
        )
    if "semloco/A1Field-v0" not in registry:
        gymnasium.register(id="semloco/A1Field-v0", entry_point=FIELD_ENTRY_POINT)
