"""Robot backends and the types they share with the controller.

The MuJoCo-backed names (`MujocoRobot`, `MujocoRobotConfig`, `SensorNoise`, and the model
loading and checking), the joint motor model (`ActuatorModel`, `ACTUATOR_PRESETS`), the
sensing profiles (`SensorProfile`, `SENSOR_PRESETS`, `SensorModel`) and the robot profiles
(`RobotProfile`, `robot_profile`) load on first use, so that importing the types, as `semloco.control`
does, imports no MuJoCo.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from semloco.lazy import lazy_attributes
from semloco.robot.base import Robot
from semloco.robot.geometry import quat_yaw_rad
from semloco.robot.safety import SafetyLimits, UnsafeCommandError, clamp_command
from semloco.robot.types import PROPRIO_DIM, MotorCommand, PrivilegedState, RobotState

if TYPE_CHECKING:
    from semloco.robot.actuator import ACTUATOR_PRESETS, ActuatorModel, TorqueEnvelope
    from semloco.robot.model_check import RobotModelError, check_model, load_robot_spec, required_names
    from semloco.robot.mujoco_robot import MujocoRobot, MujocoRobotConfig, SensorNoise
    from semloco.robot.profiles import PROFILE_NAMES, RobotProfile, robot_profile
    from semloco.robot.sensing import SENSOR_PRESETS, SensorModel, SensorProfile

_LAZY = {
    "ACTUATOR_PRESETS": "semloco.robot.actuator",
    "ActuatorModel": "semloco.robot.actuator",
    "TorqueEnvelope": "semloco.robot.actuator",
    "RobotProfile": "semloco.robot.profiles",
    "robot_profile": "semloco.robot.profiles",
    "PROFILE_NAMES": "semloco.robot.profiles",
    "MujocoRobot": "semloco.robot.mujoco_robot",
    "MujocoRobotConfig": "semloco.robot.mujoco_robot",
    "SensorNoise": "semloco.robot.mujoco_robot",
    "SENSOR_PRESETS": "semloco.robot.sensing",
    "SensorModel": "semloco.robot.sensing",
    "SensorProfile": "semloco.robot.sensing",
    "RobotModelError": "semloco.robot.model_check",
    "check_model": "semloco.robot.model_check",
    "load_robot_spec": "semloco.robot.model_check",
    "required_names": "semloco.robot.model_check",
}


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)


__all__ = [
    "ACTUATOR_PRESETS",
    "PROFILE_NAMES",
    "PROPRIO_DIM",
    "SENSOR_PRESETS",
    "ActuatorModel",
    "MotorCommand",
    "MujocoRobot",
    "MujocoRobotConfig",
    "PrivilegedState",
    "Robot",
    "RobotModelError",
    "RobotProfile",
    "RobotState",
    "SafetyLimits",
    "SensorModel",
    "SensorNoise",
    "SensorProfile",
    "TorqueEnvelope",
    "UnsafeCommandError",
    "check_model",
    "clamp_command",
    "load_robot_spec",
    "quat_yaw_rad",
    "required_names",
    "robot_profile",
]
