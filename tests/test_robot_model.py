"""The compiled robot matches what the issue and sim/assets/README.md promise."""

import mujoco
import numpy as np
import pytest

from robot.model import (
    JOINT_NAMES,
    MOTOR_TIME_CONSTANT_S,
    SERVO_BANDWIDTH_HZ,
    SERVO_DAMPING_RATIO,
    home_qpos,
    joint_group,
    load_model,
)


@pytest.fixture(scope="module")
def model():
    return load_model()


def test_joints_actuators_and_names(model):
    assert model.njnt == 25 and model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert [model.joint(i).name for i in range(1, model.njnt)] == list(JOINT_NAMES)
    assert all(model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE for i in range(1, model.njnt))
    assert [model.actuator(i).name for i in range(model.nu)] == list(JOINT_NAMES)
    for i in range(model.nu):
        assert model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT
        assert model.joint(model.actuator_trnid[i, 0]).name == model.actuator(i).name
    # every body, joint, site, sensor and collision geom is named
    for kind, n in [
        (mujoco.mjtObj.mjOBJ_BODY, model.nbody),
        (mujoco.mjtObj.mjOBJ_SITE, model.nsite),
        (mujoco.mjtObj.mjOBJ_SENSOR, model.nsensor),
    ]:
        assert all(mujoco.mj_id2name(model, kind, i) for i in range(n))
    for g in range(model.ngeom):
        if model.geom_contype[g] or model.geom_conaffinity[g]:
            assert model.geom(g).name, f"collision geom {g} has no name"


def test_measured_ranges_in_degrees(model):
    knee = model.joint("right_knee").id
    np.testing.assert_allclose(np.rad2deg(model.jnt_range[knee]), [-4.5, 120.0])
    hip = model.joint("left_hip_flexion").id
    np.testing.assert_allclose(np.rad2deg(model.jnt_range[hip]), [-44.0, 91.3])
    sh = model.joint("right_shoulder_adduction").id
    np.testing.assert_allclose(np.rad2deg(model.jnt_range[sh]), [-120.0, 1.5])


def test_mass_height_and_home(model):
    data = mujoco.MjData(model)
    mass = model.body_subtreemass[0]
    assert 55.0 <= mass <= 65.0
    # height with all joints at zero, soles on z = 0
    data.qpos[:] = model.qpos0
    mujoco.mj_forward(model, data)
    sole_z = data.site("left_sole").xpos[2]
    top = max(
        data.geom_xpos[g][2] + model.geom_rbound[g]
        for g in range(model.ngeom)
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
    )
    assert abs(sole_z) < 1e-9
    assert 1.75 <= top - sole_z <= 1.85
    # home: feet flat on the floor, CoM at the walking height above the sole centre
    data.qpos[:] = home_qpos(model)
    mujoco.mj_forward(model, data)
    for side in ("left", "right"):
        site = data.site(f"{side}_sole")
        assert abs(site.xpos[2]) < 1e-6
        np.testing.assert_allclose(site.xmat.reshape(3, 3), np.eye(3), atol=1e-6)
    assert abs(data.subtree_com[1][2] - 0.88) < 1e-3
    assert data.subtree_com[1][0] - data.site("left_sole").xpos[0] == pytest.approx(0.015, abs=1e-3)
    lo, hi = model.jnt_range[1:, 0], model.jnt_range[1:, 1]
    assert np.all(home_qpos(model)[7:] > lo) and np.all(home_qpos(model)[7:] < hi)


def test_actuator_gains_follow_reflected_inertia_and_bandwidth(model):
    for i in range(model.nu):
        name = model.actuator(i).name
        dof = model.jnt_dofadr[model.actuator_trnid[i, 0]]
        J_r = model.dof_armature[dof]
        w = 2 * np.pi * SERVO_BANDWIDTH_HZ[joint_group(name)]
        kp, kv = model.actuator_gainprm[i, 0], -model.actuator_biasprm[i, 2]
        assert kp == pytest.approx(J_r * w**2, rel=2e-3), name
        assert -model.actuator_biasprm[i, 1] == pytest.approx(kp), name
        assert kv == pytest.approx(2 * SERVO_DAMPING_RATIO * J_r * w, rel=2e-3), name
        assert model.actuator_dyntype[i] == mujoco.mjtDyn.mjDYN_FILTEREXACT
        assert model.actuator_dynprm[i, 0] == pytest.approx(MOTOR_TIME_CONSTANT_S)
        # the position targets are limited to the joint's range
        np.testing.assert_allclose(
            model.actuator_ctrlrange[i], model.jnt_range[model.actuator_trnid[i, 0]]
        )


def test_sensors_sites_cameras(model):
    names = {model.sensor(i).name: model.sensor_dim[i] for i in range(model.nsensor)}
    for side in ("left", "right"):
        assert names[f"{side}_ankle_force"] == 3 and names[f"{side}_ankle_torque"] == 3
    assert names["imu_orientation"] == 4 and names["imu_gyro"] == 3 and names["imu_accel"] == 3
    for site in ("imu", "left_sole", "right_sole"):
        assert model.site(site).id >= 0
    cam = model.camera("head_camera")
    assert model.cam_fovy[cam.id] == pytest.approx(45.0)
    assert model.camera("track").id >= 0


def test_collision_geoms_are_swept_spheres(model):
    allowed = {int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_CAPSULE)}
    for g in range(model.ngeom):
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            assert model.geom_group[g] == 2  # visual class
            continue
        name = model.geom(g).name
        if name.endswith(("_foot", "_toe")):
            assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX  # soles
        else:
            assert int(model.geom_type[g]) in allowed, name
