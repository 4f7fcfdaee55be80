import numpy as np
import pytest

from semloco.control import LocomotionController
from semloco.robot import MujocoRobot
from semloco.sim.scene import WalkSceneSpec, build_walk_scene


@pytest.fixture(scope="session")
def controller_factory():
    """Controllers are cheap to build but Pinocchio parsing is not free: share the class."""
    return LocomotionController


@pytest.fixture
def flat_robot():
    return MujocoRobot(build_walk_scene(WalkSceneSpec()), rng=np.random.default_rng(0))
