"""The stabiliser's compiled foot turn (sim/stabilizer_kernel.py) is its numpy formulation
to the bit: R_f Rx(roll) Ry(pitch) and the angular velocity's new rates."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from sim.stabilizer_kernel import turn_foot


def _rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def test_the_turn_is_numpys_to_the_bit():
    rng = np.random.default_rng(8)
    vel = np.zeros(18)
    omega = vel[6:18].reshape(2, 6)[:, 3:6]  # TaskReference's layout: views of one array
    rot = np.zeros((3, 3, 3))
    for n in range(3000):
        k = n % 2
        rot[1 + k] = pin.exp3(rng.uniform(-3, 3, 3))
        omega[k] = rng.normal(size=3)
        roll, pitch = (float(x) for x in rng.uniform(-0.12, 0.12, 2) * (n % 5 != 0))
        rates = rng.normal(size=2)
        Rf = rot[1 + k].copy()
        want_rot = Rf @ _rot_x(np.float64(roll)) @ _rot_y(np.float64(pitch))
        want_omega = omega[k] + (Rf[:, 0] * rates[0] + Rf[:, 1] * rates[1])
        turn_foot(rot[1 + k], omega[k], np.float64(roll), np.float64(pitch), *rates)
        assert np.array_equal(rot[1 + k], want_rot), n
        assert np.array_equal(omega[k], want_omega), n
