"""Load an A1 MJCF and check that it provides every name semloco relies on."""

from __future__ import annotations

from pathlib import Path

import mujoco

from semloco.resources import a1_model_path
from semloco.robot import a1


class RobotModelError(ValueError):
    """An A1 model file lacks a required element or cannot be read."""


def required_names() -> dict[str, tuple[str, ...]]:
    """The body, joint, site, sensor and camera names a substitute A1 model must provide."""
    return {
        "body": (a1.TRUNK_BODY, *a1.THIGH_BODIES, *a1.CALF_BODIES, *a1.FOOT_BODIES),
        "joint": a1.JOINT_NAMES,
        "site": (a1.IMU_SITE,),
        "sensor": (a1.IMU_QUAT_SENSOR, a1.IMU_GYRO_SENSOR, a1.IMU_ACC_SENSOR, *a1.FOOT_FORCE_SENSORS),
        "camera": (a1.FRONT_CAMERA,),
    }


_OBJ = {
    "body": mujoco.mjtObj.mjOBJ_BODY,
    "joint": mujoco.mjtObj.mjOBJ_JOINT,
    "site": mujoco.mjtObj.mjOBJ_SITE,
    "sensor": mujoco.mjtObj.mjOBJ_SENSOR,
    "camera": mujoco.mjtObj.mjOBJ_CAMERA,
}


def check_model(model: mujoco.MjModel, source: str = "model") -> None:
    """Raise `RobotModelError` naming every required element missing from ``model``.

    Also checks that each of the 12 joints is hinge-type and driven by exactly one actuator.
    """
    missing = [
        f"{kind} {name!r}"
        for kind, names in required_names().items()
        for name in names
        if mujoco.mj_name2id(model, _OBJ[kind], name) < 0
    ]
    if missing:
        raise RobotModelError(f"{source} is missing required A1 elements: {', '.join(missing)}")
    for name in a1.JOINT_NAMES:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
            raise RobotModelError(f"{source}: joint {name!r} must be a hinge")
        n_act = sum(
            1
            for i in range(model.nu)
            if model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[i, 0] == jid
        )
        if n_act != 1:
            raise RobotModelError(f"{source}: joint {name!r} needs exactly one actuator, found {n_act}")


def load_robot_spec(model_path: Path | str | None = None) -> mujoco.MjSpec:
    """Read an A1 MJCF into an `MjSpec`, with a clear error for a missing or broken file.

    Parameters
    ----------
    model_path : the MJCF file; None reads the one shipped in ``assets/a1``.

    Raises
    ------
    RobotModelError
        The file is missing, does not parse or compile, or lacks a required element.
    """
    path = Path(model_path) if model_path is not None else a1_model_path()
    if not path.is_file():
        raise RobotModelError(f"A1 model file not found: {path}")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        check_model(spec.compile(), source=str(path))
    except ValueError as err:  # mujoco reports parse/compile errors as ValueError
        if isinstance(err, RobotModelError):
            raise
        raise RobotModelError(f"cannot read A1 model {path}: {err}") from err
    return spec
