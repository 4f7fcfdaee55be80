"""The simulated A1 on a terrain world, with the ground's feel wired in before every substep."""

from __future__ import annotations

from semloco.robot import MujocoRobot, MujocoRobotConfig
from semloco.terrain.drag import LayerDrag
from semloco.terrain.world import TiledWorld


def robot_on_world(world: TiledWorld, config: MujocoRobotConfig) -> tuple[MujocoRobot, LayerDrag]:
    """A `MujocoRobot` on ``world``'s model whose feet feel the ground: their plates laid on the
    continuous surface (where the world has them), then the vegetation and mud layer's drag,
    refreshed once per control tick, both before every physics substep.

    Returns
    -------
    robot, drag : the robot and its `LayerDrag` (reset it whenever the robot is placed anew).
    """
    robot = MujocoRobot(world.model, config)
    if world.foot_ground is not None:  # the feet's plates first: the drag reads the feet after
        robot.before_substep.append(world.foot_ground)
    drag = LayerDrag(world.layers, world.model, refresh_every=config.substeps)
    robot.before_substep.append(drag)
    return robot, drag
