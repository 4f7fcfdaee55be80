"""The locomotion controller and its parts; nothing here imports MuJoCo."""

from semloco.control.controller import (
    ControllerConfig,
    ControllerDiagnostics,
    ControllerMode,
    LocomotionController,
    stand_up_on,
)
from semloco.control.estimation import GroundEstimator, VelocityEstimator, fit_ground_normal
from semloco.control.gait import (
    GaitParams,
    GaitSelector,
    LegMode,
    SchedulerConfig,
    Skill,
    TrotScheduler,
)
from semloco.control.kinematics import A1Kinematics, leg_fk, leg_ik
from semloco.control.mpc import ConvexMpc, MpcConfig, MpcProblem, MpcSolution, MpcWeights
from semloco.control.qp_backend import select_qp_backend
from semloco.control.swing import raibert_landing, swing_point

__all__ = [
    "A1Kinematics",
    "ControllerConfig",
    "ControllerDiagnostics",
    "ControllerMode",
    "ConvexMpc",
    "GaitParams",
    "GaitSelector",
    "GroundEstimator",
    "LegMode",
    "LocomotionController",
    "MpcConfig",
    "MpcProblem",
    "MpcSolution",
    "MpcWeights",
    "SchedulerConfig",
    "Skill",
    "TrotScheduler",
    "VelocityEstimator",
    "fit_ground_normal",
    "leg_fk",
    "leg_ik",
    "raibert_landing",
    "select_qp_backend",
    "stand_up_on",
    "swing_point",
]
