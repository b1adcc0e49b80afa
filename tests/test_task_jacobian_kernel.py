"""robot/task_jacobian_kernel.py: the task Jacobian's rows and the CoM are pinocchio's
jacobianCenterOfMass and getFrameJacobian(LOCAL_WORLD_ALIGNED), to the bit."""

import numpy as np
import pinocchio as pin

from robot.control_law import ControlLaw
from robot.kinematics import load_pin_model


def test_the_rows_and_the_com_are_pinocchios_to_the_bit():
    """At random configurations (base anywhere, joints across their ranges) the law's J
    (CoM, upper body's angular, both soles) and com_m equal pinocchio's own functions on a
    separate data object, bit for bit, zero columns included."""
    model = load_pin_model()
    law = ControlLaw(model=model)
    ref = model.createData()
    rng = np.random.default_rng(8)
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    for n in range(40):
        q = pin.neutral(model)
        q[:3] = rng.normal(size=3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.uniform(lo, hi)
        law.kinematics(q)
        pin.computeJointJacobians(model, ref, q)
        J_com = pin.jacobianCenterOfMass(model, ref, False)
        assert np.array_equal(law.J[0:3], J_com), n
        assert np.array_equal(law.com_m, ref.com[0]), n
        torso = pin.getFrameJacobian(model, ref, law.torso_frame, pin.LOCAL_WORLD_ALIGNED)
        assert np.array_equal(law.J[3:6], torso[3:]), n
        for k, fid in enumerate(law.sole_frames):
            sole = pin.getFrameJacobian(model, ref, fid, pin.LOCAL_WORLD_ALIGNED)
            assert np.array_equal(law.J[6 + 6 * k : 12 + 6 * k], sole), (n, k)
    assert np.count_nonzero(law.J[6:12] == 0.0) > 0  # the other leg's columns stay zero
