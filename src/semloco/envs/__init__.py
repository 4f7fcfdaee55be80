"""Gymnasium environments: `A1TerrainEnv` and its wrappers (registered by ``import semloco``)."""

from semloco.envs.a1_terrain import A1TerrainEnv, EnvTiming
from semloco.envs.wrappers import RecoverFromFailures

ENV_IDS = ("semloco/A1Terrain-v0", "semloco/A1TerrainMotor-v0")


def register_envs() -> None:
    """Register the env ids with Gymnasium (idempotent)."""
    import gymnasium

    registry = gymnasium.envs.registration.registry
    if "semloco/A1Terrain-v0" not in registry:
        gymnasium.register(id="semloco/A1Terrain-v0", entry_point="semloco.envs.a1_terrain:A1TerrainEnv")
    if "semloco/A1TerrainMotor-v0" not in registry:
        gymnasium.register(
            id="semloco/A1TerrainMotor-v0",
            entry_point="semloco.envs.a1_terrain:A1TerrainEnv",
            kwargs={"action_mode": "motor"},
        )


__all__ = ["ENV_IDS", "A1TerrainEnv", "EnvTiming", "RecoverFromFailures", "register_envs"]
