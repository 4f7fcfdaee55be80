"""A1 leg kinematics and rigid-body quantities from Pinocchio, read from the same MJCF.

All positions here are in the *base* (trunk) frame, with the trunk frame origin as origin.
Leg IK is closed-form for the A1's leg structure (abduction about x, then thigh and calf
about y); its link lengths and offsets are read from the model, not hard-coded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from semloco.resources import a1_model_path
from semloco.robot import a1


@dataclass(frozen=True)
class LegGeometry:
    """One leg's geometry in the base frame (m).

    Attributes
    ----------
    hip_pos : (3,) abduction-joint origin in the base frame.
    hip_offset_y : signed y offset from the abduction joint to the thigh joint (left +).
    thigh_length, calf_length : lengths from thigh joint to knee and knee to foot centre.
    """

    hip_pos: np.ndarray
    hip_offset_y: float
    thigh_length: float
    calf_length: float


def leg_fk(geom: LegGeometry, q_leg: np.ndarray) -> np.ndarray:
    """Foot centre in the base frame for leg angles ``q_leg = (hip, thigh, calf)``.

    ``p = hip_pos + Rx(q0) · (−l2 sin q1 − l3 sin(q1+q2),  d,  −l2 cos q1 − l3 cos(q1+q2))``
    """
    q0, q1, q2 = q_leg
    l2, l3, d = geom.thigh_length, geom.calf_length, geom.hip_offset_y
    x = -l2 * np.sin(q1) - l3 * np.sin(q1 + q2)
    zs = -l2 * np.cos(q1) - l3 * np.cos(q1 + q2)
    c, s = np.cos(q0), np.sin(q0)
    return geom.hip_pos + np.array([x, c * d - s * zs, s * d + c * zs])


def leg_ik(geom: LegGeometry, foot_pos: np.ndarray) -> np.ndarray:
    """Leg angles (hip, thigh, calf) that put the foot centre at ``foot_pos`` (base frame).

    Knee-backward solution (calf angle negative), foot below the hip. Unreachable targets
    are projected onto the workspace boundary rather than producing NaN.
    """
    fx, fy, fz = np.asarray(foot_pos, float).tolist()
    return np.array(_ik_floats(_leg_constants(geom), fx, fy, fz))


def _leg_constants(geom: LegGeometry) -> tuple[float, ...]:
    hx, hy, hz = np.asarray(geom.hip_pos, float).tolist()
    return hx, hy, hz, float(geom.hip_offset_y), float(geom.thigh_length), float(geom.calf_length)


def _ik_floats(leg: tuple[float, ...], fx: float, fy: float, fz: float) -> tuple[float, float, float]:
    # Python floats: numpy costs ~1 µs per call on scalars, and the IK runs every tick
    hx, hy, hz, d, l2, l3 = leg
    x, y, z = fx - hx, fy - hy, fz - hz
    # knee from the distance thigh-joint→foot: |p|² = d² + l2² + l3² + 2 l2 l3 cos q2
    cos_knee = (x * x + y * y + z * z - d * d - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
    q2 = -math.acos(min(max(cos_knee, -1.0), 1.0))
    # sagittal chain: x = −(a sin q1 + b cos q1) with a = l2 + l3 cos q2, b = l3 sin q2
    a, b = l2 + l3 * math.cos(q2), l3 * math.sin(q2)
    r = math.hypot(a, b)
    # r = 0 only with the foot on the thigh joint (l2 = l3): numpy's ±inf / NaN there
    ratio = -x / r if r > 0.0 else (math.copysign(math.inf, -x) if x else math.nan)
    q1 = math.asin(min(max(ratio, -1.0), 1.0)) - math.atan2(b, a)
    # abduction rotates (d, zs) in the y-z plane onto (y, z); zs < 0 is the sagittal height
    zs = -math.sqrt(max(y * y + z * z - d * d, 0.0))
    q0 = (math.atan2(z, y) - math.atan2(zs, d) + math.pi) % (2.0 * math.pi) - math.pi
    return q0, q1, q2


def stack_geometry(geoms: tuple[LegGeometry, ...]) -> tuple[tuple[float, ...], ...]:
    """Leg geometries as float tuples ``(hip x, y, z, hip_offset_y, thigh, calf)``, one per leg."""
    return tuple(_leg_constants(g) for g in geoms)


def legs_ik(geometry: tuple[tuple[float, ...], ...], foot_pos: np.ndarray) -> np.ndarray:
    """`leg_ik` for all legs at once: ``foot_pos`` (n, 3) → joint angles (3n,).

    ``geometry`` is `stack_geometry` of the legs.
    """
    rows = np.asarray(foot_pos, float).tolist()
    return np.array(
        [q for leg, (fx, fy, fz) in zip(geometry, rows, strict=True) for q in _ik_floats(leg, fx, fy, fz)]
    )


_LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """``index`` as a slice when it is a contiguous increasing run, else unchanged."""
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return index


def _quaternion_xyzw(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion ``(x, y, z, w)`` of a rotation matrix, by Eigen's branch on the largest
    diagonal term (what ``pin.Quaternion(R)`` computes, without its ~3 µs of binding overhead)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    trace = r00 + r11 + r22
    if trace > 0.0:
        t = math.sqrt(trace + 1.0)
        w, t = 0.5 * t, 0.5 / t
        return (r21 - r12) * t, (r02 - r20) * t, (r10 - r01) * t, w
    diag = (r00, r11, r22)
    i = 0 if r00 >= r11 else 1
    i = 2 if r22 > diag[i] else i
    j, k = (i + 1) % 3, (i + 2) % 3
    m = ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22))
    t = math.sqrt(m[i][i] - m[j][j] - m[k][k] + 1.0)
    v = [0.0, 0.0, 0.0]
    v[i] = 0.5 * t
    t = 0.5 / t
    w = (m[k][j] - m[j][k]) * t
    v[j] = (m[j][i] + m[i][j]) * t
    v[k] = (m[k][i] + m[i][k]) * t
    return v[0], v[1], v[2], w


class A1Kinematics:
    """Foot positions, foot Jacobians and composite inertia of the A1 (Pinocchio).

    Parameters
    ----------
    model_path : A1 MJCF (default: the shipped model). Pinocchio reads it directly.
    """

    def __init__(self, model_path: Path | str | None = None):
        path = str(model_path or a1_model_path())
        self.model = pin.buildModelFromMJCF(path)
        self.data = self.model.createData()
        missing = [n for n in (*a1.JOINT_NAMES,) if not self.model.existJointName(n)]
        missing += [n for n in a1.FOOT_BODIES if not self.model.existFrame(n)]
        if missing:
            raise ValueError(f"{path}: Pinocchio model lacks {missing}")
        self._joint_q = np.array([self.model.joints[self.model.getJointId(n)].idx_q for n in a1.JOINT_NAMES])
        self._joint_v = np.array([self.model.joints[self.model.getJointId(n)].idx_v for n in a1.JOINT_NAMES])
        self._foot_frames = [self.model.getFrameId(n) for n in a1.FOOT_BODIES]
        self._q = pin.neutral(self.model)
        self._gravity_q = self._q.copy()
        # contiguous index runs (the usual layout) as slices: views instead of gathers per tick
        self._q_ix, self._v_ix = _as_slice(self._joint_q), _as_slice(self._joint_v)
        self._leg_v_ix = [_as_slice(self._joint_v[3 * leg : 3 * leg + 3]) for leg in range(a1.NUM_LEGS)]
        self._gravity_data = self.model.createData()
        self.foot_jacobians6 = np.zeros((a1.NUM_LEGS, 6, 3))
        self.total_mass_kg = float(sum(inertia.mass for inertia in self.model.inertias))
        self.joint_damping = np.array(self.model.damping)[self._joint_v]
        """Passive viscous damping of each joint in the description (Nm·s/rad)."""
        self.legs = tuple(self._leg_geometry(leg) for leg in range(a1.NUM_LEGS))
        self._stacked_legs = stack_geometry(self.legs)

    def _leg_geometry(self, leg: int) -> LegGeometry:
        names = a1.JOINT_NAMES[3 * leg : 3 * leg + 3]
        hip, thigh, calf = (self.model.getJointId(n) for n in names)
        # positions at the neutral configuration, relative to the trunk frame
        q = pin.neutral(self.model)
        data = self.model.createData()
        pin.forwardKinematics(self.model, data, q)
        pin.updateFramePlacements(self.model, data)
        base = data.oMi[self.model.parents[hip]].translation
        hip_pos = data.oMi[hip].translation - base
        thigh_pos = data.oMi[thigh].translation - base
        calf_pos = data.oMi[calf].translation - base
        foot_pos = data.oMf[self._foot_frames[leg]].translation - base
        return LegGeometry(
            hip_pos=hip_pos.copy(),
            hip_offset_y=float(thigh_pos[1] - hip_pos[1]),
            thigh_length=float(np.linalg.norm(calf_pos - thigh_pos)),
            calf_length=float(np.linalg.norm(foot_pos - calf_pos)),
        )

    def update(self, q_joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Foot positions ``(4, 3)`` and leg Jacobians ``(4, 3, 3)`` in the base frame.

        ``jacobians[leg]`` maps that leg's joint velocities (hip, thigh, calf) to its foot
        velocity relative to the trunk, expressed in the base frame. The full 6-D Jacobians
        (linear rows, then angular rows: the foot's twist relative to the trunk) are kept in
        ``self.foot_jacobians6`` (4, 6, 3).
        """
        self._q[self._q_ix] = q_joints
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, self._q)
        pin.updateFramePlacements(model, data)
        pos = np.empty((a1.NUM_LEGS, 3))
        jac6, oMf, frame_jacobian = self.foot_jacobians6, data.oMf, pin.getFrameJacobian
        for leg, frame in enumerate(self._foot_frames):
            pos[leg] = oMf[frame].translation
            jac6[leg] = frame_jacobian(model, data, frame, _LOCAL_WORLD_ALIGNED)[:, self._leg_v_ix[leg]]
        return pos, jac6[:, :3, :].copy()

    def leg_gravity_torques(self, q_joints: np.ndarray, R_wb: np.ndarray) -> np.ndarray:
        """Joint torques (12,) that hold the leg links against gravity at base attitude ``R_wb``.

        The joint part of the floating-base gravity vector: what each motor must add so that a
        leg's own weight does not eat into the foot force (stance) or sag the swing (swing).
        """
        q = self._gravity_q
        q[self._q_ix] = q_joints
        q[3:7] = _quaternion_xyzw(R_wb)  # Pinocchio stores (x, y, z, w)
        g = pin.computeGeneralizedGravity(self.model, self._gravity_data, q)
        return g[self._v_ix]

    def composite_inertia(self, q_joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Locked whole-body inertia about the COM (3, 3) and COM position (3,), base frame."""
        q = self._q.copy()
        q[self._joint_q] = q_joints
        data = self.model.createData()
        pin.ccrba(self.model, data, q, np.zeros(self.model.nv))
        com = pin.centerOfMass(self.model, data, q)
        return np.array(data.Ig.inertia), np.array(com)

    def ik(self, leg: int, foot_pos: np.ndarray) -> np.ndarray:
        """Closed-form leg IK (see `leg_ik`) for one leg."""
        return leg_ik(self.legs[leg], foot_pos)

    def ik_all(self, foot_pos: np.ndarray) -> np.ndarray:
        """Closed-form IK of all legs (see `legs_ik`): (4, 3) foot positions → (12,) angles."""
        return legs_ik(self._stacked_legs, foot_pos)

    def fk(self, leg: int, q_leg: np.ndarray) -> np.ndarray:
        """Closed-form leg FK (see `leg_fk`) for one leg."""
        return leg_fk(self.legs[leg], q_leg)
