"""Gymnasium environments: `A1TerrainEnv` and its wrappers, `A1FieldEnv` (a goal on a field of
terrains; all registered by ``import semloco``), `A1RobotEnv` and `A1FieldRobotEnv` (the
same APIs over a robot, ``robot=``);
`A1TerrainDmEnv`, the same env behind the ``dm_env`` interface (dm_control, Acme).

The env classes load on first use (they import MuJoCo); registering the ids does not.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from semloco.envs.registration import ENV_IDS, register_envs
from semloco.lazy import lazy_attributes

if TYPE_CHECKING:
    from semloco.envs.a1_field import A1FieldEnv
    from semloco.envs.a1_field_robot import A1FieldRobotEnv
    from semloco.envs.a1_robot import A1RobotEnv
    from semloco.envs.a1_terrain import A1TerrainEnv
    from semloco.envs.config import EnvConfig, EnvTiming
    from semloco.envs.dm_env_adapter import A1TerrainDmEnv
    from semloco.envs.factory import make_field_env, make_terrain_env
    from semloco.envs.wrappers import RecoverFromFailures

_LAZY = {
    "A1FieldEnv": "semloco.envs.a1_field",
    "A1FieldRobotEnv": "semloco.envs.a1_field_robot",
    "A1TerrainDmEnv": "semloco.envs.dm_env_adapter",
    "A1RobotEnv": "semloco.envs.a1_robot",
    "A1TerrainEnv": "semloco.envs.a1_terrain",
    "EnvConfig": "semloco.envs.config",
    "EnvTiming": "semloco.envs.config",
    "RecoverFromFailures": "semloco.envs.wrappers",
    "make_field_env": "semloco.envs.factory",
    "make_terrain_env": "semloco.envs.factory",
}


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)


__all__ = [
    "ENV_IDS",
    "A1FieldEnv",
    "A1FieldRobotEnv",
    "A1RobotEnv",
    "A1TerrainDmEnv",
    "A1TerrainEnv",
    "EnvConfig",
    "EnvTiming",
    "RecoverFromFailures",
    "make_field_env",
    "make_terrain_env",
    "register_envs",
]
