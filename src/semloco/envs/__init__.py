"""Gymnasium environments: one env, `SemlocoEnv`, composed of a task (`TrailTask`, `FieldTask`)
and a backend (`MujocoBackend` on a terrain world, `UdpBackend` on a robot), built by the
entry points of its registered ids (`make_terrain_env`, `make_field_env`; ``import semloco``
registers the ids); the `RecoverFromFailures` wrapper; `A1TerrainDmEnv`, the trail env behind
the ``dm_env`` interface (dm_control, Acme).

The env modules load on first use (they import MuJoCo); registering the ids does not.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from semloco.envs.registration import ENV_IDS, register_envs
from semloco.lazy import lazy_attributes

if TYPE_CHECKING:
    from semloco.envs.backends import MujocoBackend, UdpBackend
    from semloco.envs.config import EnvConfig, EnvTiming
    from semloco.envs.dm_env_adapter import A1TerrainDmEnv
    from semloco.envs.env import SemlocoEnv
    from semloco.envs.factory import make_field_env, make_terrain_env
    from semloco.envs.tasks import FieldTask, TrailTask
    from semloco.envs.wrappers import RecoverFromFailures

_LAZY = {
    "A1TerrainDmEnv": "semloco.envs.dm_env_adapter",
    "EnvConfig": "semloco.envs.config",
    "EnvTiming": "semloco.envs.config",
    "FieldTask": "semloco.envs.tasks",
    "MujocoBackend": "semloco.envs.backends",
    "RecoverFromFailures": "semloco.envs.wrappers",
    "SemlocoEnv": "semloco.envs.env",
    "TrailTask": "semloco.envs.tasks",
    "UdpBackend": "semloco.envs.backends",
    "make_field_env": "semloco.envs.factory",
    "make_terrain_env": "semloco.envs.factory",
}


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)


__all__ = [
    "ENV_IDS",
    "A1TerrainDmEnv",
    "EnvConfig",
    "EnvTiming",
    "FieldTask",
    "MujocoBackend",
    "RecoverFromFailures",
    "SemlocoEnv",
    "TrailTask",
    "UdpBackend",
    "make_field_env",
    "make_terrain_env",
    "register_envs",
]
