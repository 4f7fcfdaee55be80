"""`make_terrain_env` and `make_field_env`: the entry points of the env ids
(`semloco.envs.registration`)."""

from __future__ import annotations

from semloco.envs.a1_field import A1FieldEnv
from semloco.envs.a1_field_robot import A1FieldRobotEnv
from semloco.envs.a1_robot import A1RobotEnv
from semloco.envs.a1_terrain import A1TerrainEnv


def _sim_or_robot(sim_cls, robot_cls, robot, camera, kwargs):
    """``sim_cls(**kwargs)`` without a robot (``camera`` then only its on/off switch), else
    ``robot_cls(robot, camera=camera, **kwargs)``."""
    if robot is None:
        if camera is not None and not isinstance(camera, bool):
            raise ValueError("camera= is for robot=; the simulator renders its own camera")
        return sim_cls(**kwargs) if camera is None else sim_cls(camera=camera, **kwargs)
    return robot_cls(robot, camera=camera, **kwargs)


def make_terrain_env(robot=None, camera=None, **kwargs):
    """The simulated `A1TerrainEnv`, or with ``robot=`` (a ``udp://HOST:PORT`` URL or a
    `Robot`) the same API over that robot (`A1RobotEnv`).

    ``camera`` is the robot's `Camera`; without ``robot=`` it may only be the simulated env's
    own switch (True / False: render the front camera or not).
    """
    return _sim_or_robot(A1TerrainEnv, A1RobotEnv, robot, camera, kwargs)


def make_field_env(robot=None, camera=None, **kwargs):
    """The simulated `A1FieldEnv` (``semloco/A1Field-v0``), or with ``robot=`` the same task
    over that robot (`A1FieldRobotEnv`); ``camera`` as `make_terrain_env`."""
    return _sim_or_robot(A1FieldEnv, A1FieldRobotEnv, robot, camera, kwargs)
