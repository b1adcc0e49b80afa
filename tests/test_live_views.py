"""The control law's and the collision model's cached views into pinocchio's data follow
every new configuration (they are read instead of the bindings, `robot/control_law.py`)."""

import numpy as np
import pinocchio as pin
import pytest

from robot.collision_model import CollisionModel
from robot.control_law import ControlLaw, TaskReference
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import home_qpos


@pytest.fixture(scope="module")
def law():
    model = load_pin_model()
    return ControlLaw(model=model, collision=CollisionModel(model))


def configurations(model, n: int):
    rng = np.random.default_rng(11)
    q0 = mj_to_pin_q(home_qpos())
    for _ in range(n):
        q = q0.copy()
        q[:3] += rng.uniform(-0.5, 0.5, 3)
        q[3:7] = pin.Quaternion(pin.exp3(rng.uniform(-0.3, 0.3, 3))).coeffs()
        q[7:] += rng.uniform(-0.2, 0.2, q.size - 7)
        yield q


def test_the_law_reads_the_kinematics_of_the_last_configuration(law):
    model = law.model
    data = model.createData()
    ref = TaskReference()
    for q in configurations(model, 5):
        law.kinematics(q)
        e = law.task_error(ref)  # reference at the origin, identity rotations
        pin.framesForwardKinematics(model, data, q)
        com = pin.centerOfMass(model, data, q)
        np.testing.assert_allclose(law.com_m, com, atol=1e-12)  # another algorithm
        for k, fid in enumerate(law.sole_frames):
            np.testing.assert_allclose(
                -e[6 + 6 * k : 9 + 6 * k], data.oMf[fid].translation, atol=1e-12
            )
        torso = data.oMf[law.torso_frame].rotation
        np.testing.assert_allclose(e[3:6], 0.5 * pin.unSkew(torso.T - torso), atol=1e-15)


def test_the_held_columns_are_positive_zeros(law):
    ref = TaskReference()
    for q in configurations(law.model, 3):
        law.velocity(q, ref, 0.0015)
        held = law.J[:, law.held_dofs]
        assert np.all(held == 0.0) and not np.any(np.signbit(held))
        assert not np.any(np.signbit(law.grad_h[law.held_dofs]))


def test_the_broadphase_reads_the_geoms_where_they_are(law):
    cm, model = law.collision, law.model
    data = model.createData()
    for q in configurations(model, 5):
        pin.computeJointJacobians(model, data, q)
        culled = cm.compute(q, data, active_distance_m=0.1, pairs="all")
        pairs, dist = culled.pair_index.copy(), culled.distance_m.copy()
        full = cm.compute(q, data, active_distance_m=0.1, pairs="all", cull=False)
        np.testing.assert_array_equal(pairs, full.pair_index)
        np.testing.assert_array_equal(dist, full.distance_m)
