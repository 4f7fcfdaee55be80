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

from semloco.control.geometry import quat_matrix
from semloco.jit import as_array, kernel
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
    q = as_array("q_leg", q_leg, (3,))
    return legs_fk_jacobians(stack_geometry((geom,)), q, np.empty((1, 6, 3)))[0]


def leg_ik(geom: LegGeometry, foot_pos: np.ndarray) -> np.ndarray:
    """Leg angles (hip, thigh, calf) that put the foot centre at ``foot_pos`` (base frame).

    Knee-backward solution (calf angle negative), foot below the hip. Unreachable targets
    are projected onto the workspace boundary rather than producing NaN.
    """
    feet = np.ascontiguousarray(np.reshape(foot_pos, (1, 3)), float)
    return legs_ik(stack_geometry((geom,)), feet)


def stack_geometry(geoms: tuple[LegGeometry, ...]) -> np.ndarray:
    """Leg geometries as rows ``(hip x, y, z, hip_offset_y, thigh, calf)``, one per leg: (n, 6)."""
    return np.array(
        [
            [*np.asarray(g.hip_pos, float).tolist(), g.hip_offset_y, g.thigh_length, g.calf_length]
            for g in geoms
        ],
        float,
    )


def legs_ik(geometry: np.ndarray, foot_pos: np.ndarray) -> np.ndarray:
    """`leg_ik` for all legs at once: ``foot_pos`` (n, 3) → joint angles (3n,).

    ``geometry`` is `stack_geometry` of the legs.
    """
    geometry = as_array("geometry", geometry, (None, 6))
    return ik_kernel(geometry, as_array("foot_pos", foot_pos, (geometry.shape[0], 3)))


@kernel
def ik_kernel(geometry, foot_pos) -> np.ndarray:
    """`legs_ik` on arrays: geometry (n, 6), foot positions (n, 3) → angles (3n,)."""
    q = np.empty(3 * foot_pos.shape[0])
    for leg in range(foot_pos.shape[0]):
        hx, hy, hz, d, l2, l3 = geometry[leg]
        x, y, z = foot_pos[leg, 0] - hx, foot_pos[leg, 1] - hy, foot_pos[leg, 2] - hz
        # knee from the distance thigh-joint→foot: |p|² = d² + l2² + l3² + 2 l2 l3 cos q2
        cos_knee = (x * x + y * y + z * z - d * d - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
        q2 = -math.acos(min(max(cos_knee, -1.0), 1.0))
        # sagittal chain: x = −(a sin q1 + b cos q1) with a = l2 + l3 cos q2, b = l3 sin q2
        a, b = l2 + l3 * math.cos(q2), l3 * math.sin(q2)
        r = math.hypot(a, b)
        # r = 0 only with the foot on the thigh joint (l2 = l3): numpy's ±inf / NaN there
        if r > 0.0:
            ratio = -x / r
        elif x != 0.0:
            ratio = math.copysign(math.inf, -x)
        else:
            ratio = math.nan
        q1 = math.asin(min(max(ratio, -1.0), 1.0)) - math.atan2(b, a)
        # abduction rotates (d, zs) in the y-z plane onto (y, z); zs < 0 is the sagittal height
        zs = -math.sqrt(max(y * y + z * z - d * d, 0.0))
        q[3 * leg] = (math.atan2(z, y) - math.atan2(zs, d) + math.pi) % (2.0 * math.pi) - math.pi
        q[3 * leg + 1] = q1
        q[3 * leg + 2] = q2
    return q


# rows of the (19, 3) array `sensed_rows` returns
R_WB_ROWS, FEET_ROWS, LEG_JACOBIAN_ROWS = slice(0, 3), slice(3, 7), slice(7, 19)


@kernel
def sensed_rows(quat_wxyz, q, geometry, jac6) -> np.ndarray:
    """A tick's sensing in one call: the base attitude (`geometry.quat_matrix`), the foot
    positions and the legs' linear Jacobians (`legs_fk_jacobians`, which writes the 6-D ones
    into ``jac6``) as the rows of one (19, 3) array (`R_WB_ROWS`, `FEET_ROWS`,
    `LEG_JACOBIAN_ROWS`: leg by leg, 3 rows each)."""
    rows = np.empty((19, 3))
    rows[0:3] = quat_matrix(quat_wxyz)
    rows[3:7] = legs_fk_jacobians(geometry, q, jac6)
    for leg in range(jac6.shape[0]):
        rows[7 + 3 * leg : 10 + 3 * leg] = jac6[leg, 0:3]
    return rows


@kernel
def legs_fk_jacobians(geometry, q, jac6) -> np.ndarray:
    """Foot positions (n, 3) of `leg_fk` for all legs, and their 6-D Jacobians written into
    ``jac6`` (n, 6, 3): linear rows, then angular rows, base frame, relative to the trunk.

    The abduction axis is x; thigh and calf turn about the abducted y axis ``Rx(q0) e_y``.
    """
    legs = geometry.shape[0]
    pos = np.empty((legs, 3))
    for leg in range(legs):
        hx, hy, hz, d, l2, l3 = geometry[leg]
        q0, q1, q2 = q[3 * leg], q[3 * leg + 1], q[3 * leg + 2]
        s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
        x = -l2 * s1 - l3 * s12
        zs = -l2 * c1 - l3 * c12
        c, s = np.cos(q0), np.sin(q0)
        ry, rz = c * d - s * zs, s * d + c * zs
        pos[leg, 0], pos[leg, 1], pos[leg, 2] = hx + x, hy + ry, hz + rz
        J = jac6[leg]
        # hip: e_x × (p − hip)
        J[0, 0], J[1, 0], J[2, 0] = 0.0, -rz, ry
        # thigh and calf: Rx(q0) applied to the sagittal derivatives (zs, 0, −x) and (−l3 c12, 0, l3 s12)
        J[0, 1], J[1, 1], J[2, 1] = zs, -s * -x, c * -x
        a, b = -l3 * c12, l3 * s12
        J[0, 2], J[1, 2], J[2, 2] = a, -s * b, c * b
        J[3, 0], J[4, 0], J[5, 0] = 1.0, 0.0, 0.0
        for col in range(1, 3):
            J[3, col], J[4, col], J[5, col] = 0.0, c, s
    return pos


_LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """``index`` as a slice when it is a contiguous increasing run, else unchanged."""
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return index


@kernel
def _quaternion_xyzw(R) -> np.ndarray:
    """Unit quaternion ``(x, y, z, w)`` of a rotation matrix, by Eigen's branch on the largest
    diagonal term (what ``pin.Quaternion(R)`` computes, without its ~3 µs of binding overhead)."""
    out = np.empty(4)
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    if trace > 0.0:
        t = math.sqrt(trace + 1.0)
        w, t = 0.5 * t, 0.5 / t
        out[0], out[1], out[2], out[3] = (
            (R[2, 1] - R[1, 2]) * t,
            (R[0, 2] - R[2, 0]) * t,
            (R[1, 0] - R[0, 1]) * t,
            w,
        )
        return out
    i = 0 if R[0, 0] >= R[1, 1] else 1
    i = 2 if R[2, 2] > R[i, i] else i
    j, k = (i + 1) % 3, (i + 2) % 3
    t = math.sqrt(R[i, i] - R[j, j] - R[k, k] + 1.0)
    out[i] = 0.5 * t
    t = 0.5 / t
    out[3] = (R[k, j] - R[j, k]) * t
    out[j] = (R[j, i] + R[i, j]) * t
    out[k] = (R[k, i] + R[i, k]) * t
    return out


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
        self.stacked_legs = stack_geometry(self.legs)
        """The legs' geometry as `stack_geometry` rows (4, 6), what `ik_kernel` takes."""
        self._check_closed_form(path)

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

        Closed form (`legs_fk_jacobians`), which the constructor checked against Pinocchio.
        """
        q = as_array("q_joints", q_joints, (a1.NUM_JOINTS,))
        pos = legs_fk_jacobians(self.stacked_legs, q, self.foot_jacobians6)
        return pos, self.foot_jacobians6[:, :3, :].copy()

    def pinocchio_update(self, q_joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`update` computed by Pinocchio from the model (the reference the closed form is
        checked against): foot positions (4, 3) and 6-D foot Jacobians (4, 6, 3)."""
        q = self._q.copy()
        q[self._q_ix] = q_joints
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        pos = np.empty((a1.NUM_LEGS, 3))
        jac6 = np.empty((a1.NUM_LEGS, 6, 3))
        for leg, frame in enumerate(self._foot_frames):
            pos[leg] = data.oMf[frame].translation
            jac6[leg] = pin.getFrameJacobian(model, data, frame, _LOCAL_WORLD_ALIGNED)[:, self._leg_v_ix[leg]]
        return pos, jac6

    def _check_closed_form(self, path: str) -> None:
        """Refuse a model whose legs the closed-form kinematics (and so the IK) misdescribe."""
        rng = np.random.default_rng(0)
        scratch = np.zeros((a1.NUM_LEGS, 6, 3))
        for _ in range(3):
            q = a1.STAND_POSE_RAD + rng.uniform(-0.4, 0.4, a1.NUM_JOINTS)
            pos_ref, jac_ref = self.pinocchio_update(q)
            pos = legs_fk_jacobians(self.stacked_legs, q, scratch)
            error = max(float(np.abs(pos - pos_ref).max()), float(np.abs(scratch - jac_ref).max()))
            if error > 1e-9:
                raise ValueError(
                    f"{path}: the legs are not an A1-like chain (abduction about x, then thigh and "
                    f"calf about y): closed-form kinematics differ from Pinocchio's by {error:.3g}"
                )

    def leg_gravity_torques(self, q_joints: np.ndarray, R_wb: np.ndarray) -> np.ndarray:
        """Joint torques (12,) that hold the leg links against gravity at base attitude ``R_wb``.

        The joint part of the floating-base gravity vector: what each motor must add so that a
        leg's own weight does not eat into the foot force (stance) or sag the swing (swing).
        """
        q = self._gravity_q
        q[self._q_ix] = q_joints
        q[3:7] = _quaternion_xyzw(as_array("R_wb", R_wb, (3, 3)))  # Pinocchio stores (x, y, z, w)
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
        return legs_ik(self.stacked_legs, foot_pos)

    def fk(self, leg: int, q_leg: np.ndarray) -> np.ndarray:
        """Closed-form leg FK (see `leg_fk`) for one leg."""
        return leg_fk(self.legs[leg], q_leg)
