"""Compiled arithmetic of the servos' feed-forward (`ServoFeedforward.targets`) and of the
supported torque (`ServoFeedforward.support_torque`).

`targets` is two calls around pinocchio's inverse dynamics: :func:`velocity_targets` (the
velocity term and the ideal model's acceleration) before it, :func:`add_torque_targets`
(the torque term) after it, each the numpy formulation's arithmetic in its order
(`tests/test_servo_feedforward.py` compares the targets with it to the bit).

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


@njit(cache=True)
def velocity_targets(q, v, velocity_gain_s, ctrl, started, dt_s, v_prev, a, held):
    """ctrl = q[7:] + v[6:] velocity_gain_s (24,); with `started`, a = (v - v_prev) / dt_s
    (nv,) (kept otherwise); then v_prev = v and held[6:] = a[6:] (the base held)."""
    for k in range(ctrl.size):
        ctrl[k] = v[6 + k] * velocity_gain_s[k] + q[7 + k]
    if started:
        for k in range(a.size):
            a[k] = (v[k] - v_prev[k]) / dt_s
    v_prev[:] = v
    held[6:] = a[6:]


@njit(cache=True)
def add_torque_targets(tau_held, mask, support, support_tau, support_mask, inverse_kp,
                       torque, offset, ctrl):  # fmt: skip
    """torque = tau_held[6:] mask (+ support_tau support_mask with `support`), offset =
    torque inverse_kp, ctrl += offset (each (24,))."""
    for k in range(ctrl.size):
        t = tau_held[6 + k] * mask[k]
        if support:
            t += support_tau[k] * support_mask[k]
        torque[k] = t
        offset[k] = t * inverse_kp[k]
        ctrl[k] += offset[k]


__all__ = ["add_torque_targets", "double_support", "single_support", "velocity_targets"]
