"""robot/rotation_kernel.py: exp3_into is pinocchio's exp3, to the bit."""

import numpy as np
import pinocchio as pin

from robot.rotation_kernel import exp3_into


def test_exp3_is_pinocchios_to_the_bit():
    """Random rotation vectors from 1e-9 to 3 rad long (both of pinocchio's branches, the
    Taylor one below 2^-13 rad), zero and signed zeros: every entry equals pin.exp3's; a
    sum in another order or the wrong Taylor threshold differs in thousands of them."""
    rng = np.random.default_rng(14)
    R = np.empty((3, 3))
    n = 0
    for scale in (1e-9, 1e-6, 1e-5, 1e-4, 2e-4, 1e-3, 1e-2, 0.1, 1.0, 3.0):
        for _ in range(2000):
            v = rng.standard_normal(3) * scale * rng.random()
            exp3_into(v[0], v[1], v[2], R)
            assert R.tobytes() == pin.exp3(v).tobytes(), v
            n += 1
    for v in (np.zeros(3), np.array([-0.0, 0.0, -0.0]), np.array([1e-300, 0.0, 0.0])):
        exp3_into(v[0], v[1], v[2], R)
        assert R.tobytes() == pin.exp3(v).tobytes(), v
    assert n == 20000
