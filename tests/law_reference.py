"""The control law's numpy formulation, as it ran before `robot/control_law_kernel.py`
compiled it: the reference the compiled law is checked against, to the bit
(`tests/test_control_law_kernel.py`). Only the arithmetic between pinocchio's calls differs
from `ControlLaw`; the kinematics, distances and state are the law's own.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from robot.control_law import ControlLaw, TaskReference

_ROTATION_ROWS = np.array([[3, 4, 5], [9, 10, 11], [15, 16, 17]])
_VEE_PLUS = np.array([7, 2, 3])
_VEE_MINUS = np.array([5, 6, 1])


def clamp_at_limits(lim, q, v, J, xd, g, dt_s) -> None:
    """JointLimitClamp's numpy apply (robot/joint_limits.py), on the clamp `lim`."""
    nxt = v[6:] * dt_s + q[7:]
    bad = ((nxt > lim.hi) | (nxt < lim.lo)) & lim.limited
    if lim.n_clamped:
        lim.clamped[:] = False
        lim.gain[:] = 0.0
        lim.v_clamped[:] = 0.0
        lim.n_clamped = 0
    if not np.count_nonzero(bad):
        return
    Jf = J * lim.row_weight[:, None]
    gf = lim.g_free
    gf[:] = g
    clamped, gain, vc = lim.clamped, lim.gain, lim.v_clamped
    qj = q[7:]
    for _ in range(lim.max_rounds):
        new = np.flatnonzero(bad)
        if not new.size:
            break
        bound = np.where(nxt[new] > lim.hi[new], lim.hi[new], lim.lo[new])
        outside = (qj[new] > lim.hi[new]) | (qj[new] < lim.lo[new])
        step = np.where(outside, max(lim.return_time_s, dt_s), dt_s)
        cols = 6 + new
        clamped[cols] = True
        gain[cols] = -1.0 / step
        vc[cols] = (bound - qj[new]) / step
        Jf[:, cols] = 0.0
        gf[cols] = 0.0
        b = lim.row_weight * (xd - J[:, clamped] @ vc[clamped]) + Jf @ gf
        _, y, info = dposv(Jf @ Jf.T + lim.lam2_eye, b)
        if info != 0:
            raise np.linalg.LinAlgError(f"clamped task system not positive definite ({info})")
        free = Jf.T @ y - gf
        v[~clamped] = free[~clamped]
        v[clamped] = vc[clamped]
        nxt = v[6:] * dt_s + qj
        bad = ((nxt > lim.hi) | (nxt < lim.lo)) & lim.limited & ~clamped[6:]
    lim.J_free = Jf
    lim.n_clamped = int(clamped.sum())


class NumpyControlLaw(ControlLaw):
    """`ControlLaw` with its pre-kernel numpy `velocity`."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._eye6 = np.eye(6)
        self._rot_err = np.zeros((3, 3))

    def numpy_task_error(self, ref: TaskReference) -> np.ndarray:
        """w_d - w(q) (18,) after :meth:`kinematics`.

        Positions: differences. Orientations: e_o = 1/2 vee(R_e - R_e^T) with
        R_e = R_d R^T, i.e. sin(angle) * axis of the rotation from the current to the desired
        frame (Luh, Walker and Paul's orientation error): equal to the rotation vector to
        first order, and cheap; the errors the law corrects are small.
        """
        e = self.error
        R = self._R
        R[0], R[1], R[2] = self._frame_rotations
        np.subtract(ref.com_pos_m, self.com_m, out=e[0:3])
        np.subtract(ref.foot_pos_m[0], self.sole_positions_m[0], out=e[6:9])
        np.subtract(ref.foot_pos_m[1], self.sole_positions_m[1], out=e[12:15])
        Re = np.matmul(ref.rot, R.transpose(0, 2, 1)).reshape(3, 9)  # (3, 3 x 3)
        rot_err = self._rot_err
        # (R_e[2, 1] - R_e[1, 2], R_e[0, 2] - R_e[2, 0], R_e[1, 0] - R_e[0, 1]) per frame
        np.subtract(Re[:, _VEE_PLUS], Re[:, _VEE_MINUS], out=rot_err)
        rot_err *= 0.5
        e[_ROTATION_ROWS] = rot_err
        return e

    def nullspace_gradient(self, q: np.ndarray) -> np.ndarray:
        """grad H_y (nv,) at q: zero on the base and the held joints (uses the last qd)."""
        cfg, g = self.config, self.grad_h
        np.multiply(self.joint_limit_gain, q[7:] - self.nominal_posture, out=g[6:])
        if cfg.k_angular_momentum > 0.0:
            A_z = pin.computeCentroidalMap(self.model, self.data, q)[5]  # (nv,)
            g += (cfg.k_angular_momentum * float(A_z @ self.v_prev)) * A_z
        np.copyto(g, 0.0, where=self._zero_gradient)
        return g

    def _apply_offset(self, ref: TaskReference) -> TaskReference:
        """w = w_d + beta(phase) * offset on the swing foot's rows (eq. 11's state)."""
        out = self.tracked_reference
        out.pos[:] = ref.pos
        out.rot[:] = ref.rot
        out.vel[:] = ref.vel
        out.swing, out.swing_phase = ref.swing, ref.swing_phase
        k = ref.swing
        if k < 0 or not (np.count_nonzero(self.offset) or np.count_nonzero(self.offset_rate)):
            return out
        beta, dbeta = self.blend(ref.swing_phase, ref.swing_duration_s)
        off = self.offset
        out.foot_pos_m[k] += beta * off[:3]
        out.rot[1 + k] = pin.exp3(beta * off[3:]) @ ref.rot[1 + k]
        rows = slice(6 + 6 * k, 12 + 6 * k)
        out.vel[rows] += beta * self.offset_rate + dbeta * off
        return out

    def _collision_terms(self, q: np.ndarray, ref: TaskReference, dt_s: float) -> None:
        """Distances, the self-collision gradient (into grad_h) and xd_coll (offset_rate,
        advanced linearly implicitly over dt_s, module docstring).

        One distance call per tick for the self pairs and the swing leg's environment pairs.
        """
        cfg, col = self.config, self.collision
        d_a = cfg.activation_distance_m
        k = ref.swing
        mask = self.pair_mask_for(ref)
        self.h_coll = 0.0
        self.min_env_distance_m = np.inf
        self.min_self_distance_m = np.inf
        rate = self.offset_rate
        rate[:] = 0.0
        implicit = self.implicit
        implicit[:] = self._eye6
        coupled = False  # a pair couples the offset's rows in the implicit factor
        if mask is not None:
            res = col.compute(q, self.data, active_distance_m=d_a, pairs=mask)
            self.distances = res
            if res.distance_m.size:
                d = res.distance_m
                is_self = self.is_self_pair[res.pair_index]
                is_body = self.is_body_pair[res.pair_index]
                w = (d_a - d) / d_a**2  # (k,)
                self.h_coll = float(np.sum((d_a - d) ** 2)) / d_a**2
                if is_self.any():
                    self.min_self_distance_m = float(d[is_self].min())
                    self.grad_h -= (2.0 * cfg.k_self_collision) * (w[is_self] @ res.J_d[is_self])
                if is_body.any():
                    # upper body near an obstacle: pushed away in the nullspace
                    self.min_env_distance_m = float(d[is_body].min())
                    self.grad_h -= (2.0 * cfg.k_body_collision) * (w[is_body] @ res.J_d[is_body])
                env = ~is_self & ~is_body
                if env.any() and k >= 0:
                    self.min_env_distance_m = min(self.min_env_distance_m, float(d[env].min()))
                    J_d = res.J_d[env]  # (p, nv)
                    grad = -2.0 * (w[env] @ J_d)  # grad H_RCA over v (nv,)
                    J_sw = self.J[6 + 6 * k : 12 + 6 * k]  # (6, nv) S* J_w
                    rhs = J_sw @ np.concatenate([grad[:, None], J_d.T], axis=1)  # (6, 1 + p)
                    _, x, info = dposv(J_sw @ J_sw.T + self._lam2_eye[:6, :6], rhs)
                    if info == 0:
                        rate -= cfg.k_avoid_m2_per_s * x[:, 0]
                        B = x[:, 1:]  # (6, p): the pairs' distances move by B^T d(offset)
                        self.implicit_coupling = dt_s * 2.0 * cfg.k_avoid_m2_per_s / d_a**2
                        implicit += self.implicit_coupling * (B @ B.T)
                        coupled = True
        if k >= 0:
            rate -= self.offset / cfg.offset_return_s
            implicit += (dt_s / cfg.offset_return_s) * self._eye6
            if not coupled:
                rate /= implicit[0, 0]  # no pair: a scalar factor
            else:
                _, sol, info = dposv(implicit, rate)
                if info == 0:
                    rate[:] = sol

    def velocity(self, q: np.ndarray, ref: TaskReference, dt_s: float) -> np.ndarray:
        """Eq. (10)-(12): qd (nv,) at q for a forward-Euler step of dt_s [s] (the clamp at
        the joint limits and the offset's implicit factor depend on it); also sets
        `offset_rate`, the swing reference's rate.

        The reference actually tracked is w = w_d + offset on the swing foot's rows.
        """
        if self.resets_offset(ref):
            self.offset[:] = 0.0  # a new swing starts on its planned path
        self._offset_swing, self._offset_phase = ref.swing, ref.swing_phase
        self.kinematics(q)
        J = self.J  # (18, nv), the held joints' and the toes' columns are zero
        np.copyto(J, 0.0, where=self._held_columns)
        g = self.nullspace_gradient(q)
        if self.collision is not None:
            self._collision_terms(q, ref, dt_s)
            np.copyto(g, 0.0, where=self._zero_gradient)
        wref = self._apply_offset(ref)
        e = self.numpy_task_error(wref)
        xd = self.xd
        np.multiply(e, self.config.k_task_per_s, out=xd)
        xd += wref.vel
        _, y, info = dposv(J @ J.T + self._lam2_eye, xd + J @ g)
        if info != 0:
            raise np.linalg.LinAlgError(f"task-space system not positive definite (info {info})")
        np.subtract(J.T @ y, g, out=self.v)
        lim = self.limits
        lim.row_weight = self._row_weights[ref.swing]
        clamp_at_limits(lim, q, self.v, J, xd, g, dt_s)
        self.n_clamped = lim.n_clamped
        toe = self.toe_dofs
        self.v[toe] = ref.toe_rate_radps + self.config.k_task_per_s * (ref.toe_rad - q[self._toe_q])
        self.v_prev[:] = self.v
        return self.v

