"""Compiled arithmetic of the servos' supported torque (`ServoFeedforward.support_torque`).

After pinocchio's inverse dynamics and sole Jacobians, the contact-consistent torque is a
dozen small numpy operations (the stance wrench from the base's six equations, or the two
soles' weighted split in double support, and the joints' share of it), whose overhead was a
tenth of a controller tick. Here they run as one compiled call each, with numpy's products
through BLAS in numpy's layouts and the very LAPACK `dgesv` that `scipy.linalg.lapack`
wraps, so that every servo target is the same to the bit (`tests/test_servo_feedforward.py`
compares them with the numpy formulation).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from robot.numeric_kernels import gesv


@njit(cache=True)
def _joint_share(jac, f):
    """jac[:, 6:]^T f (24,): numpy's strided product is BLAS's column kernel, as here."""
    return np.dot(np.asfortranarray(jac[:, 6:].T), f)


@njit(cache=True)
def single_support(tau, jac, stance, wrench):
    """One sole carries the robot: its wrench f solves jac[:, :6]^T f = tau[:6] (into
    wrench[6 stance : 6 stance + 6], the rest zero); returns (tau[6:] - jac[:, 6:]^T f, info)."""
    f, info = gesv(jac[:, :6].T, tau[:6])
    wrench[:] = 0.0
    if info != 0:
        return tau[6:].copy(), info
    wrench[6 * stance : 6 * stance + 6] = f
    return tau[6:] - _joint_share(jac, f), 0


@njit(cache=True)
def double_support(tau, jac_left, jac_right, left, right, base, w, wrench):
    """Both soles carry it, by shares left and right: the least weighted norm split of the
    base wrench (ServoFeedforward.support_torque); returns (joint torques, info)."""
    base[:6] = jac_left[:, :6]
    base[6:] = jac_right[:, :6]
    w[:6] = left
    w[6:] = right
    weighted = w.reshape(12, 1) * base
    y, info = gesv(np.dot(base.T, weighted), tau[:6])
    if info != 0:
        wrench[:] = 0.0
        return tau[6:].copy(), info
    f = w * np.dot(base, y)
    wrench[:] = f
    return tau[6:] - _joint_share(jac_left, f[:6]) - _joint_share(jac_right, f[6:]), 0


__all__ = ["double_support", "single_support"]
