"""pinocchio, built from the same MJCF, agrees with MuJoCo's kinematics (tolerance 1e-9)."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from robot.kinematics import (
    jacobian_pin_to_mj,
    load_pin_model,
    mj_to_pin_q,
    mj_to_pin_v,
    pin_to_mj_q,
    pin_to_mj_v,
)
from robot.model import JOINT_NAMES, load_model

TOL = 1e-9
N_CONFIGS = 25


@pytest.fixture(scope="module")
def models():
    return load_model(), load_pin_model()


def random_state(mj_model: mujoco.MjModel, rng: np.random.Generator):
    qpos = np.zeros(mj_model.nq)
    qpos[:3] = rng.uniform(-2.0, 2.0, 3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    lo, hi = mj_model.jnt_range[1:, 0], mj_model.jnt_range[1:, 1]
    qpos[7:] = rng.uniform(lo, hi)
    qvel = rng.normal(size=mj_model.nv)
    return qpos, qvel


def test_same_joints_in_same_order(models):
    mj_model, pin_model = models
    mj_names = [mj_model.joint(i).name for i in range(1, mj_model.njnt)]
    pin_names = list(pin_model.names)[2:]
    assert mj_names == list(JOINT_NAMES) == pin_names
    assert pin_model.nq == mj_model.nq and pin_model.nv == mj_model.nv
    np.testing.assert_allclose(
        pin_model.lowerPositionLimit[7:], mj_model.jnt_range[1:, 0], atol=TOL
    )
    np.testing.assert_allclose(
        pin_model.upperPositionLimit[7:], mj_model.jnt_range[1:, 1], atol=TOL
    )


def test_state_conversion_round_trip():
    rng = np.random.default_rng(0)
    mj_model = load_model()
    for _ in range(N_CONFIGS):
        qpos, qvel = random_state(mj_model, rng)
        q = mj_to_pin_q(qpos)
        np.testing.assert_allclose(pin_to_mj_q(q), qpos, atol=1e-15)
        v = mj_to_pin_v(qpos, qvel)
        np.testing.assert_allclose(pin_to_mj_v(q, v), qvel, atol=1e-12)


def test_total_mass(models):
    mj_model, pin_model = models
    assert abs(pin.computeTotalMass(pin_model) - mj_model.body_subtreemass[0]) < TOL


def test_placements_com_and_jacobians_agree(models):
    mj_model, pin_model = models
    mj_data = mujoco.MjData(mj_model)
    pin_data = pin_model.createData()
    rng = np.random.default_rng(1)
    body_frames = {
        mj_model.body(b).name: pin_model.getFrameId(mj_model.body(b).name, pin.BODY)
        for b in range(1, mj_model.nbody)
    }
    site_frames = {
        mj_model.site(s).name: pin_model.getFrameId(mj_model.site(s).name)
        for s in range(mj_model.nsite)
        if pin_model.existFrame(mj_model.site(s).name)
    }
    assert {"left_sole", "right_sole", "imu"} <= set(site_frames)
    jacp, jacr = np.zeros((3, mj_model.nv)), np.zeros((3, mj_model.nv))
    for _ in range(N_CONFIGS):
        qpos, qvel = random_state(mj_model, rng)
        mj_data.qpos[:] = qpos
        mj_data.qvel[:] = qvel
        mujoco.mj_forward(mj_model, mj_data)
        q = mj_to_pin_q(qpos)
        v = mj_to_pin_v(qpos, qvel)
        pin.forwardKinematics(pin_model, pin_data, q, v)
        pin.computeJointJacobians(pin_model, pin_data, q)
        pin.updateFramePlacements(pin_model, pin_data)
        R_world_root = mj_data.xmat[1].reshape(3, 3)
        for b, (name, fid) in enumerate(body_frames.items(), start=1):
            oMf = pin_data.oMf[fid]
            np.testing.assert_allclose(oMf.translation, mj_data.xpos[b], atol=TOL, err_msg=name)
            np.testing.assert_allclose(
                oMf.rotation, mj_data.xmat[b].reshape(3, 3), atol=TOL, err_msg=name
            )
            J = pin.getFrameJacobian(pin_model, pin_data, fid, pin.LOCAL_WORLD_ALIGNED)
            J = jacobian_pin_to_mj(J, R_world_root)
            mujoco.mj_jac(mj_model, mj_data, jacp, jacr, mj_data.xpos[b], b)
            np.testing.assert_allclose(J[:3], jacp, atol=TOL, err_msg=name)
            np.testing.assert_allclose(J[3:], jacr, atol=TOL, err_msg=name)
            # The same Jacobian maps the converted velocities to the same twist.
            np.testing.assert_allclose(
                J @ qvel, np.concatenate([jacp @ qvel, jacr @ qvel]), atol=1e-8
            )
        for name, fid in site_frames.items():
            s = mj_model.site(name).id
            np.testing.assert_allclose(
                pin_data.oMf[fid].translation, mj_data.site_xpos[s], atol=TOL
            )
            J = jacobian_pin_to_mj(
                pin.getFrameJacobian(pin_model, pin_data, fid, pin.LOCAL_WORLD_ALIGNED),
                R_world_root,
            )
            mujoco.mj_jacSite(mj_model, mj_data, jacp, jacr, s)
            np.testing.assert_allclose(J[:3], jacp, atol=TOL, err_msg=name)
            np.testing.assert_allclose(J[3:], jacr, atol=TOL, err_msg=name)
        com = pin.centerOfMass(pin_model, pin_data, q)
        np.testing.assert_allclose(com, mj_data.subtree_com[0], atol=TOL)
        Jcom = jacobian_pin_to_mj(pin.jacobianCenterOfMass(pin_model, pin_data, q), R_world_root)
        mujoco.mj_jacSubtreeCom(mj_model, mj_data, jacp, 0)
        np.testing.assert_allclose(Jcom, jacp, atol=TOL)
