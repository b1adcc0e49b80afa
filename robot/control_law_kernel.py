"""Compiled arithmetic of one control-law call (:meth:`robot.control_law.ControlLaw.velocity`).

Between pinocchio's calls (kinematics, Jacobians, the centroidal map, the distances) the law
of eq. (10) is some sixty small numpy operations: the nullspace gradient, the collision
terms and the offset's implicit step, the tracked reference, the task error, the damped
solve, the clamp at the joint limits and the toes. Their call overhead, not their
arithmetic, was most of a call (about 130 of 260 us per prediction sample). Here they run
as one compiled call (numba, a wheel, no compiler at install time).

The arithmetic is numpy's, in numpy's order, so that every result is the same to the bit:

- products go through BLAS as numpy's do (numba's ``np.dot`` calls scipy's OpenBLAS with
  the same kernels: ``J @ J.T``, ``J @ g``, ``J.T @ y``, ``w @ J_d``, 3 x 3 products);
- the Cholesky solves call the very LAPACK ``dposv`` that ``scipy.linalg.lapack.dposv``
  wraps (its symbol from ``scipy.linalg.cython_lapack``), with the wrapper's copies to
  Fortran order;
- the one sum, the collision potential, is numpy's pairwise summation (:func:`pairwise_sum`).

``tests/test_control_law_kernel.py`` checks the compiled law against the numpy law it
replaced (``tests/law_reference.py``), to the bit, over rollouts with collision pairs,
clamped joints and swings.

Every constant enters through the arguments (numba's cache would keep a module constant
compiled in): ``fparams`` and ``iparams`` pack the scalars (:data:`F_PARAMS`,
:data:`I_PARAMS`), ``fout`` and ``iout`` return them (:data:`F_OUT`, :data:`I_OUT`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from robot.numeric_kernels import pairwise_sum
from robot.numeric_kernels import posv as _posv
from robot.rotation_kernel import exp3_into

#: The scalars of ``fparams``, in order.
F_PARAMS = (
    "k_task_per_s",  # K [1/s]
    "activation_distance_m",  # d_a [m]
    "k_self_collision",
    "k_body_collision",
    "k_avoid_m2_per_s",
    "offset_return_s",
    "dt_s",
    "beta",  # the swing offset's blend and its rate [1/s]
    "dbeta",
    "k_angular_momentum",
    "clamp_return_time_s",
)
#: The integers of ``iparams``, in order: the swinging foot (-1 none), whether there is a
#: collision model, whether distances were computed, the clamp's rounds, the clamped joints
#: of the last call.
I_PARAMS = ("swing", "has_collision", "has_distances", "clamp_rounds", "n_clamped_before")
#: ``fout``: the collision potential, the smallest env and self distances [m], the offset's
#: implicit coupling dt 2 k / d_a^2.
F_OUT = ("h_coll", "min_env_distance_m", "min_self_distance_m", "implicit_coupling")
#: ``iout``: the task solve's LAPACK info, the clamp's (0: fine), the clamped joints.
I_OUT = ("info", "clamp_info", "n_clamped")
K_TASK, D_A, K_SELF, K_BODY, K_AVOID, T_RETURN, DT, BETA, DBETA, K_AM, CLAMP_RETURN = range(11)
SWING, HAS_COLLISION, HAS_DISTANCES, CLAMP_ROUNDS, N_CLAMPED_BEFORE = range(5)


@njit(cache=True)
def _solve_spd(a, b, ints):
    """x of a x = b (a (n, n) symmetric positive definite, b (n,)) as
    ``scipy.linalg.lapack.dposv(a, b)`` (the wrapper's copies in Fortran order): (x, info)."""
    bf = b.copy().reshape(1, b.size)
    info = _posv(np.ascontiguousarray(a.T), bf, ints)
    return bf[0], info


@njit(cache=True)
def _solve_spd_columns(a, b, ints):
    """As :func:`_solve_spd` for b (n, r): returns x transposed (r, n) (row j: column j of
    x) and info."""
    bf = np.ascontiguousarray(b.T)
    info = _posv(np.ascontiguousarray(a.T), bf, ints)
    return bf, info


@njit(cache=True)
def _rows(a, mask):
    """The rows of a where mask (C-contiguous copy), as numpy's a[mask]."""
    return a[np.flatnonzero(mask)]


@njit(cache=True)
def _collision_terms(J, g, d, pair_index, J_d, is_self_pair, is_body_pair, lam2_6, offset,
                     rate, implicit, f, i, fout, ints):  # fmt: skip
    """The distances' share of the law: self and body gradients into g, the swing leg's
    xd_coll and the offset's linearly implicit step into rate and implicit (ControlLaw's
    module docstring, `_collision_terms`)."""
    d_a, k = f[D_A], i[SWING]
    fout[0], fout[1], fout[2] = 0.0, np.inf, np.inf
    rate[:] = 0.0
    implicit[:] = 0.0
    for r in range(6):
        implicit[r, r] = 1.0
    coupled = False
    if i[HAS_DISTANCES] and d.size:
        is_self = is_self_pair[pair_index]
        is_body = is_body_pair[pair_index]
        w = (d_a - d) / d_a**2
        fout[0] = pairwise_sum((d_a - d) ** 2) / d_a**2
        if is_self.any():
            fout[2] = d[is_self].min()
            g -= (2.0 * f[K_SELF]) * np.dot(w[is_self], _rows(J_d, is_self))
        if is_body.any():
            fout[1] = d[is_body].min()
            g -= (2.0 * f[K_BODY]) * np.dot(w[is_body], _rows(J_d, is_body))
        env = ~is_self & ~is_body
        if env.any() and k >= 0:
            fout[1] = min(fout[1], d[env].min())
            J_de = _rows(J_d, env)  # (p, nv)
            grad = -2.0 * np.dot(w[env], J_de)
            J_sw = J[6 + 6 * k : 12 + 6 * k]
            m = np.empty((J.shape[1], 1 + J_de.shape[0]))
            m[:, 0] = grad
            m[:, 1:] = J_de.T
            xt, info = _solve_spd_columns(np.dot(J_sw, J_sw.T) + lam2_6, np.dot(J_sw, m), ints)
            if info == 0:
                rate -= f[K_AVOID] * xt[0]
                B = np.ascontiguousarray(xt[1:].T)  # (6, p)
                fout[3] = f[DT] * 2.0 * f[K_AVOID] / d_a**2
                implicit += fout[3] * np.dot(B, B.T)
                coupled = True
    if k >= 0:
        rate -= offset / f[T_RETURN]
        c = f[DT] / f[T_RETURN]
        for r in range(6):
            for s in range(6):
                implicit[r, s] += c * (1.0 if r == s else 0.0)
        if not coupled:
            rate /= implicit[0, 0]
        else:
            sol, info = _solve_spd(implicit, rate, ints)
            if info == 0:
                rate[:] = sol


@njit(cache=True)
def _track(ref_pos, ref_rot, ref_vel, offset, rate, exp_rot, pos, rot, vel, f, k):
    """The tracked reference w = w_d + beta * offset on the swing foot's rows."""
    pos[:] = ref_pos
    rot[:] = ref_rot
    vel[:] = ref_vel
    if k < 0 or not (np.count_nonzero(offset) or np.count_nonzero(rate)):
        return
    beta, dbeta = f[BETA], f[DBETA]
    pos[3 + 3 * k : 6 + 3 * k] += beta * offset[:3]
    rot[1 + k] = np.dot(exp_rot, ref_rot[1 + k])
    vel[6 + 6 * k : 12 + 6 * k] += beta * rate + dbeta * offset


@njit(cache=True)
def task_error_kernel(pos, rot, com, r_torso, r_left, r_right, p_left, p_right, R, e):
    """w_d - w(q) (ControlLaw.task_error): differences, 1/2 vee(R_d R^T - (R_d R^T)^T)."""
    e[0:3] = pos[0:3] - com
    e[6:9] = pos[3:6] - p_left
    e[12:15] = pos[6:9] - p_right
    R[0], R[1], R[2] = r_torso, r_left, r_right
    for fr in range(3):
        Re = np.dot(rot[fr], R[fr].T)
        e[3 + 6 * fr] = 0.5 * (Re[2, 1] - Re[1, 2])
        e[4 + 6 * fr] = 0.5 * (Re[0, 2] - Re[2, 0])
        e[5 + 6 * fr] = 0.5 * (Re[1, 0] - Re[0, 1])


@njit(cache=True)
def _clamp_round(q, v, J, xd, Jf, gf, bad, nxt, lo, hi, row_weight, lam2c, clamped, gain,
                 vc, dt, return_time, ints):  # fmt: skip
    """One round of JointLimitClamp.apply: clamp the joints in `bad`, re-solve the rest.
    Returns the solve's LAPACK info."""
    qj = q[7:]
    for j in np.flatnonzero(bad):
        bound = hi[j] if nxt[j] > hi[j] else lo[j]
        outside = qj[j] > hi[j] or qj[j] < lo[j]
        step = max(return_time, dt) if outside else dt
        c = 6 + j
        clamped[c] = True
        gain[c] = -1.0 / step
        vc[c] = (bound - qj[j]) / step
        Jf[:, c] = 0.0
        gf[c] = 0.0
    cols = np.flatnonzero(clamped)
    # numpy's J[:, clamped] is laid out in Fortran order: its product runs BLAS's column
    # kernel, whose sums differ in the last bit from the row kernel's
    Jc = np.asfortranarray(J[:, cols])
    b = row_weight * (xd - np.dot(Jc, vc[cols])) + np.dot(Jf, gf)
    y, info = _solve_spd(np.dot(Jf, Jf.T) + lam2c, b, ints)
    if info != 0:
        return info
    free = np.dot(Jf.T, y) - gf
    for c in range(v.size):
        v[c] = vc[c] if clamped[c] else free[c]
    return 0


@njit(cache=True)
def _clamp(q, v, J, xd, g, lo, hi, limited, row_weight, lam2c, clamped, gain, vc, Jf, gf,
           f, i, iout, ints):  # fmt: skip
    """JointLimitClamp.apply (robot/joint_limits.py): v clamped in place; iout[2] the
    clamped joints, iout[1] a failed solve's info."""
    dt = f[DT]
    nxt = v[6:] * dt + q[7:]
    bad = ((nxt > hi) | (nxt < lo)) & limited
    if i[N_CLAMPED_BEFORE]:
        clamped[:] = False
        gain[:] = 0.0
        vc[:] = 0.0
    iout[2] = 0
    if not np.count_nonzero(bad):
        return
    for r in range(J.shape[0]):
        Jf[r] = J[r] * row_weight[r]
    gf[:] = g
    for _ in range(i[CLAMP_ROUNDS]):
        if not np.count_nonzero(bad):
            break
        info = _clamp_round(q, v, J, xd, Jf, gf, bad, nxt, lo, hi, row_weight, lam2c,
                            clamped, gain, vc, dt, f[CLAMP_RETURN], ints)  # fmt: skip
        if info != 0:
            iout[1] = info
            return
        nxt = v[6:] * dt + q[7:]
        bad = ((nxt > hi) | (nxt < lo)) & limited & ~clamped[6:]
    iout[2] = np.count_nonzero(clamped)


@njit(cache=True)
def velocity_kernel(q, J, A_z, v_prev, g, d, pair_index, J_d, consts, ref, state, clamp,
                    rotations, f, i, fout, iout):  # fmt: skip
    """Eq. (10) after the kinematics: ControlLaw.velocity's arithmetic (module docstring).

    consts: (held_columns, zero_gradient, joint_limit_gain, nominal_posture, lam2_eye,
    is_self_pair, is_body_pair, toe_dofs, toe_q); ref: (pos, rot, vel, toe_rad,
    toe_rate_radps); state (written): (offset, offset_rate, implicit, exp_rot (in a swing,
    exp3 of beta times the offset's rotation), tracked pos, rot, vel, error, xd, v);
    clamp: (lo, hi, limited, row_weight, lam2_eye, clamped, gain,
    v_clamped, J_free, g_free); rotations: (com, torso, left and right sole rotations and
    positions, R scratch (3, 3, 3)).
    """
    held, zero_grad, jl_gain, nominal, lam2, is_self, is_body, toe_dofs, toe_q = consts
    offset, rate, implicit, exp_rot, t_pos, t_rot, t_vel, e, xd, v = state
    com, r_torso, r_left, r_right, p_left, p_right, R = rotations
    ints = np.zeros(5, np.int32)
    iout[0], iout[1] = 0, 0
    if i[SWING] >= 0:  # exp3(beta * offset_rot), pinocchio's to the bit (rotation_kernel)
        beta = f[BETA]
        exp3_into(beta * offset[3], beta * offset[4], beta * offset[5], exp_rot)
    for c in np.flatnonzero(held):
        J[:, c] = 0.0
    g[6:] = jl_gain * (q[7:] - nominal)
    if f[K_AM] > 0.0:
        g += (f[K_AM] * np.dot(A_z, v_prev)) * A_z
    g[zero_grad] = 0.0
    if i[HAS_COLLISION]:
        _collision_terms(J, g, d, pair_index, J_d, is_self, is_body, lam2[:6, :6], offset,
                         rate, implicit, f, i, fout, ints)  # fmt: skip
        g[zero_grad] = 0.0
    _track(ref[0], ref[1], ref[2], offset, rate, exp_rot, t_pos, t_rot, t_vel, f, i[SWING])
    task_error_kernel(t_pos, t_rot, com, r_torso, r_left, r_right, p_left, p_right, R, e)
    xd[:] = e * f[K_TASK]
    xd += t_vel
    y, info = _solve_spd(np.dot(J, J.T) + lam2, xd + np.dot(J, g), ints)
    if info != 0:
        iout[0] = info
        return
    v[:] = np.dot(J.T, y) - g
    lo, hi, limited, row_weight, lam2c, clamped, gain, vc, Jf, gf = clamp
    _clamp(q, v, J, xd, g, lo, hi, limited, row_weight, lam2c, clamped, gain, vc, Jf, gf,
           f, i, iout, ints)  # fmt: skip
    if iout[1] != 0:
        return
    for t in range(toe_dofs.size):
        v[toe_dofs[t]] = ref[4][t] + f[K_TASK] * (ref[3][t] - q[toe_q[t]])
    v_prev[:] = v


@njit(cache=True)
def advance_offset(offset, rate, dt):
    """offset += dt * rate in place (ControlLaw.advance during a swing): numpy's
    ``offset += dt * rate`` entry by entry, the product then the sum, without its two
    array operations' overhead."""
    for j in range(offset.size):
        offset[j] += dt * rate[j]


__all__ = [
    "F_OUT",
    "F_PARAMS",
    "I_OUT",
    "I_PARAMS",
    "advance_offset",
    "task_error_kernel",
    "velocity_kernel",
]
