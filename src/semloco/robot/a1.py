"""Unitree A1 constants: names, joint order, limits and poses (one place for every MJCF name).

Joint order everywhere in semloco is the A1's own: legs FR=0, FL=1, RR=2, RL=3, and within a
leg hip (abduction), thigh, calf, so joint ``j = 3 * leg + k``.
"""

from __future__ import annotations

import numpy as np

LEG_NAMES: tuple[str, ...] = ("FR", "FL", "RR", "RL")
"""Leg order of every 4-vector and (4, 3) array."""

JOINT_KINDS: tuple[str, ...] = ("hip", "thigh", "calf")
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{kind}_joint" for leg in LEG_NAMES for kind in JOINT_KINDS)
"""The 12 actuated joints, in A1 order."""

NUM_LEGS = 4
NUM_JOINTS = 12

TRUNK_BODY = "trunk"
FOOT_BODIES: tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEG_NAMES)
CALF_BODIES: tuple[str, ...] = tuple(f"{leg}_calf" for leg in LEG_NAMES)
THIGH_BODIES: tuple[str, ...] = tuple(f"{leg}_thigh" for leg in LEG_NAMES)
IMU_SITE = "imu"
IMU_QUAT_SENSOR = "imu_quat"
IMU_GYRO_SENSOR = "imu_gyro"
IMU_ACC_SENSOR = "imu_acc"
FOOT_FORCE_SENSORS: tuple[str, ...] = tuple(f"{leg}_foot_force" for leg in LEG_NAMES)
FRONT_CAMERA = "front_camera"
FRONT_CAMERA_POS_B_M = np.array([0.27, 0.0, 0.03])
"""Where the front camera sits on the trunk (trunk frame, m; the shipped MJCF's ``pos``)."""
FRONT_CAMERA_XYAXES_B = np.array([[0.0, -1.0, 0.0], [0.0872, 0.0, 0.9962]])
"""The camera's image-right and image-up axes in the trunk frame (the MJCF's ``xyaxes``): it
looks forward, pitched 5° down; MuJoCo cameras look along their -z."""
FRONT_CAMERA_FOVY_DEG = 56.5
"""Vertical field of view of the front camera (degrees)."""

FOOT_PRIORITY = 1
"""Contact priority of the foot spheres in the shipped MJCF (``assets/a1``)."""
GROUND_PRIORITY = FOOT_PRIORITY + 1
"""Contact priority of every ground geom (floor, ramps, terrain tiles): above the foot's, so a
foot contact uses the ground's friction rather than the foot's own."""

CONTROL_DT_S = 0.0025
"""The A1's control period (s): one motor command every 2.5 ms, 400 Hz (paper). The default of
every robot's, controller's and env's period."""

TORQUE_LIMIT_NM = 33.5
"""Peak motor torque of every A1 joint (Nm)."""
VELOCITY_LIMIT_RADPS = 21.0

# Per joint kind: (lower, upper) in rad, from the A1 description.
_KIND_LIMITS = {"hip": (-0.802, 0.802), "thigh": (-1.05, 4.19), "calf": (-2.70, -0.916)}
JOINT_LOWER_RAD = np.array([_KIND_LIMITS[k][0] for _ in LEG_NAMES for k in JOINT_KINDS])
JOINT_UPPER_RAD = np.array([_KIND_LIMITS[k][1] for _ in LEG_NAMES for k in JOINT_KINDS])

STAND_POSE_RAD = np.tile([0.0, 0.9, -1.8], NUM_LEGS)
"""Nominal standing joint angles; the trunk is then about `STAND_HEIGHT_M` above flat ground."""
STAND_HEIGHT_M = 0.27
"""Trunk height above flat ground in the standing pose (m): what four-leg balance holds."""
PLACE_HEIGHT_M = 0.29
"""Trunk height above the ground at which a robot is placed in the standing pose before it
settles (m): 2 cm above `STAND_HEIGHT_M`, so that no foot starts inside the ground."""
LIE_POSE_RAD = np.tile([0.0, 1.25, -2.65], NUM_LEGS)
"""Folded pose used by sit-down (trunk resting close to the ground)."""

POS_STOP_F = 2.146e9
"""Sentinel q_des that disables a joint's position loop (Unitree ``PosStopF``)."""
VEL_STOP_F = 16000.0
"""Sentinel dq_des that disables a joint's velocity loop (Unitree ``VelStopF``)."""
