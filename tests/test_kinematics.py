import mujoco
import numpy as np
import pinocchio as pin
import pytest

from semloco.control import A1Kinematics, leg_fk, leg_ik
from semloco.resources import a1_model_path
from semloco.robot import a1


@pytest.fixture(scope="module")
def kin():
    return A1Kinematics()


def _random_pose(rng):
    q = np.empty(12)
    for leg in range(4):
        q[3 * leg] = rng.uniform(-0.5, 0.5)
        q[3 * leg + 1] = rng.uniform(-0.2, 1.8)
        q[3 * leg + 2] = rng.uniform(-2.6, -1.0)
    return q


def test_ik_inverts_fk_on_random_reachable_poses(kin):
    rng = np.random.default_rng(1)
    for _ in range(200):
        q = _random_pose(rng)
        for leg in range(4):
            p = leg_fk(kin.legs[leg], q[3 * leg : 3 * leg + 3])
            q_back = leg_ik(kin.legs[leg], p)
            np.testing.assert_allclose(leg_fk(kin.legs[leg], q_back), p, atol=1e-9)
            np.testing.assert_allclose(q_back, q[3 * leg : 3 * leg + 3], atol=1e-7)
        np.testing.assert_allclose(
            kin.ik_all(np.array([leg_fk(kin.legs[i], q[3 * i : 3 * i + 3]) for i in range(4)])), q, atol=1e-7
        )


def test_closed_form_fk_matches_pinocchio(kin):
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = _random_pose(rng)
        feet, _ = kin.update(q)
        for leg in range(4):
            np.testing.assert_allclose(kin.fk(leg, q[3 * leg : 3 * leg + 3]), feet[leg], atol=1e-12)


def test_pinocchio_and_mujoco_agree_on_feet_and_jacobians():
    """Same MJCF, two engines: foot positions within 1 mm, foot Jacobians within 1e-6."""
    path = str(a1_model_path())
    mj = mujoco.MjModel.from_xml_path(path)
    md = mujoco.MjData(mj)
    pm = pin.buildModelFromMJCF(path)
    pd = pm.createData()
    rng = np.random.default_rng(3)
    mj_q = [mj.jnt_qposadr[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in a1.JOINT_NAMES]
    mj_v = [mj.jnt_dofadr[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in a1.JOINT_NAMES]
    pin_q = [pm.joints[pm.getJointId(n)].idx_q for n in a1.JOINT_NAMES]
    pin_v = [pm.joints[pm.getJointId(n)].idx_v for n in a1.JOINT_NAMES]
    for _ in range(10):
        joints = _random_pose(rng)
        base = rng.normal(size=3) * 0.3
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)  # (w, x, y, z)
        md.qpos[:3], md.qpos[3:7] = base, quat
        md.qpos[mj_q] = joints
        mujoco.mj_kinematics(mj, md)
        mujoco.mj_comPos(mj, md)
        q = pin.neutral(pm)
        q[:3], q[3:6], q[6] = base, quat[1:], quat[0]
        q[pin_q] = joints
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        for name in a1.FOOT_BODIES:
            bid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, name)
            fid = pm.getFrameId(name)
            np.testing.assert_allclose(pd.oMf[fid].translation, md.xpos[bid], atol=1e-3)
            jacp = np.zeros((3, mj.nv))
            mujoco.mj_jacBody(mj, md, jacp, None, bid)
            J = pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(J[:3, pin_v], jacp[:, mj_v], atol=1e-6)


def test_model_masses_agree_between_engines(kin):
    mj = mujoco.MjModel.from_xml_path(str(a1_model_path()))
    assert kin.total_mass_kg == pytest.approx(float(mj.body_mass.sum()))
