"""Robot backends and the types they share with the controller."""

from semloco.robot.base import Robot
from semloco.robot.model_check import RobotModelError, check_model, required_names
from semloco.robot.mujoco_robot import MujocoRobot, MujocoRobotConfig, SensorNoise
from semloco.robot.safety import SafetyLimits, UnsafeCommandError, clamp_command
from semloco.robot.types import MotorCommand, PrivilegedState, RobotState

__all__ = [
    "MotorCommand",
    "MujocoRobot",
    "MujocoRobotConfig",
    "PrivilegedState",
    "Robot",
    "RobotModelError",
    "RobotState",
    "SafetyLimits",
    "SensorNoise",
    "UnsafeCommandError",
    "check_model",
    "clamp_command",
    "required_names",
]
