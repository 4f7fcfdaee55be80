"""Gymnasium environments: `A1TerrainEnv` and its wrappers (registered by ``import semloco``)."""

from semloco.envs.a1_robot import A1RobotEnv
from semloco.envs.a1_terrain import A1TerrainEnv, EnvTiming
from semloco.envs.wrappers import RecoverFromFailures

ENV_IDS = ("semloco/A1Terrain-v0", "semloco/A1TerrainMotor-v0")


def make_terrain_env(robot=None, camera=None, **kwargs):
    """Entry point of the env ids: the simulated `A1TerrainEnv`, or with ``robot=`` (a
    ``udp://HOST:PORT`` URL or a `Robot`) the same API over that robot (`A1RobotEnv`)."""
    if robot is None:
        if camera is not None:
            raise ValueError("camera= is for robot=; the simulator renders its own camera")
        return A1TerrainEnv(**kwargs)
    return A1RobotEnv(robot, camera=camera, **kwargs)


def register_envs() -> None:
    """Register the env ids with Gymnasium (idempotent)."""
    import gymnasium

    registry = gymnasium.envs.registration.registry
    if "semloco/A1Terrain-v0" not in registry:
        gymnasium.register(id="semloco/A1Terrain-v0", entry_point="semloco.envs:make_terrain_env")
    if "semloco/A1TerrainMotor-v0" not in registry:
        gymnasium.register(
            id="semloco/A1TerrainMotor-v0",
            entry_point="semloco.envs:make_terrain_env",
            kwargs={"action_mode": "motor"},
        )


__all__ = [
    "ENV_IDS",
    "A1RobotEnv",
    "A1TerrainEnv",
    "EnvTiming",
    "RecoverFromFailures",
    "make_terrain_env",
    "register_envs",
]
