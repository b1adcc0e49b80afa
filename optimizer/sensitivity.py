"""Analytical gradient of the predicted cost: forward sensitivities, paper eq. (15).

The prediction (`optimizer/prediction.py`) integrates x_{i+1} = x_i (+) dt_i f(x_i, w_d,i(p),
wd_d,i(p)) with forward Euler and sums the cost of eq. (3) over the steps. Differentiating the
discrete recursion (eq. 14) gives the recursion of the sensitivities X_i = dx_i/dp (eq. 15):

    X_{i+1} = d(x (+) dt f)/dx X_i + dt df/dw_d dw_d,i/dp + dt df/dwd_d dwd_d,i/dp,   X_0 = 0

and dH_opt/dp = sum_i dt_i dh_i/dx X_i + dh_i/dv dv_i/dp alongside. This module runs the very
control law of the prediction (`ControlLaw.velocity`, so that the value trajectory and the
cost are the prediction's to the last bit) and propagates the m = n_opt columns of X next to it.

State x of `ControlLaw.step` (everything that one call hands to the next):
- q: the configuration; its sensitivity lives in the tangent space (nv rows; a perturbation
  is q (+) dq = pin.integrate(q, dq)), and q <- integrate(q, v dt) is differentiated with
  `pin.dIntegrate` (ARG0 for q, ARG1 for the increment);
- offset, the swing reference's offset w - w_d (6), zero again at each new swing;
- offset_rate of the previous call (6): `_apply_offset` adds beta * offset_rate to the swing
  rows of wd before the collision terms recompute it;
- v_prev, the previous call's qd (nv), read by the angular-momentum criterion.

df/dq along a direction dq (all of it analytic):
- task Jacobian: dJ dq of the frame rows from `computeJointJacobiansTimeVariation` with dq as
  the velocity (the time variation along q(t) = q (+) t dq is the directional derivative),
  `getFrameJacobianTimeVariation(LOCAL_WORLD_ALIGNED)`; the CoM rows and A_z (the z row of the
  centroidal momentum matrix) from `computeCentroidalMapTimeVariation` (A_g[:3] = m J_com);
  its angular rows are right only multiplied by dq itself (measured: they miss
  -[v_com]x A_lin), so that term is added back for the matrix A_z;
- the damped pseudo-inverse: v = J^T y - g with M y = b, M = J J^T + lambda^2 I,
  b = K e + wd + J g: dy = M^-1 (db - (dJ J^T + J dJ^T) y), dv = dJ^T y + J^T dy - dg;
- the task error: positions -J dq; orientations e_o = 1/2 vee(R_e - R_e^T), R_e = R_d R^T:
  de_o = 1/2 (tr(R_e) I - R_e) dth_d - 1/2 (tr(R_e) I - R_e^T) J_ang dq (dth_d: the world
  rotation increment of R_d; with the identity B^T [a]x + [a]x B = [(tr(B) I - B) a]x);
- the reference offset: rot = exp3(beta a) R_d moves by the left Jacobian of SO(3) (a: the
  offset's rotation vector);
- the nullspace gradient: joint limits / posture (diagonal), the angular-momentum term
  k A_z (A_z . v_prev) (dA_z and the v_prev sensitivity), the self-collision term;
- collision terms (self in grad H_y, environment in offset_rate): with w_s = (d_a - d_s)/d_a^2,
  dd_s = J_d,s dq and dJ_d,s dq from the witness points' motion (see :func:`_pair_motion`).

Witness points: J_d = sum_sides +-[n; c x n]^T J_world[:, support] with c the witness point of
each shape's core (segment of a capsule, box, sphere centre; n^T J_p is the same for the
surface point p = c +- r n). Its derivative needs dn and dc. On each side the closest
feature of the core is an affine set c + U s (a point: U empty; a capsule's segment interior
or a box edge: one column; a box face: two), fixed on its link; the optimality conditions
U_i^T (c2 - c1) = 0, differentiated, give the sliding ds and so dc_i = J_c,i dq + U_i ds_i and
dn = (I - n n^T) d(c2 - c1) / D with D = |c2 - c1|. This is exact for the shapes in use
(capsule, sphere, box, with or without swept-sphere rounding) while the closest features stay
the same and D > 0; for parallel features (a face parallel to a face or an edge, parallel
segments) the witness point is not unique and the distance is not twice differentiable: the
minimum-norm sliding is used (counted in `SensitivityResult.degenerate_pairs`). Shapes with
curved closest features that are not spheres (an obstacle cylinder's rim, convex meshes) are
treated with the witness point held fixed on its body (counted in `approximate_pairs`).

Dependence on p: the references' rotations (yaws) do not depend on p; the swing foot's rows
are linear in the control-point offsets (`SwingFootTrajectory.dpos_doffsets`,
`dvel_doffsets`, exact); the CoM rows by finite differences of the pattern, as the paper
does (the three-mass collocation couples them to H and, weakly, to the swing).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
from scipy.linalg import cho_factor, cho_solve

from optimizer.prediction import Predictor
from optimizer.rollout import fill_reference, time_grid
from planner.swing_spline import SwingFootTrajectory
from planner.walking_pattern import FEET, StepParams, StepPattern
from robot.control_law import TaskReference

#: Witness points closer than this to a face of a box core (or to a capsule's segment end)
#: count as on it [m].
FEATURE_TOL_M = 1e-6


# ------------------------------------------------------------------------------ references
@dataclass
class ReferenceSensitivity:
    """dw_d/dp and dwd_d/dp on the prediction grid, in `TaskReference`'s storage order.

    Attributes:
        d_pos: d ref.pos / dp (n, 9, m): CoM, left sole, right sole positions [m per unit p].
        d_vel: d ref.vel / dp (n, 18, m): task velocity rows [m/s or rad/s per unit p].
    """

    d_pos: np.ndarray
    d_vel: np.ndarray


def movement_jacobian(apply: Callable[[np.ndarray], StepParams], p: np.ndarray) -> np.ndarray:
    """d [vertical offsets (3), sagittal offsets (3)] / dp (6, m) of a parameterisation.

    `apply(p)` maps p to the step's `StepParams`; the offsets are affine in p for every
    parameterisation shipped (n3: fixed factors, n7: the identity), so unit differences are
    exact (up to rounding).
    """
    p = np.asarray(p, float)

    def offsets(x: np.ndarray) -> np.ndarray:
        mv = apply(x).movement
        return np.array([*mv.vertical_m, *mv.sagittal_m])

    base = offsets(p)
    out = np.empty((6, p.size))
    for j in range(p.size):
        e = p.copy()
        e[j] += 1.0
        out[:, j] = offsets(e) - base
    return out


def _foot_pose(f) -> tuple[float, float, float, float]:
    return (f.x, f.y, f.z, f.yaw)


def reference_sensitivity(
    pattern_of: Callable[[np.ndarray], StepPattern],
    p: np.ndarray,
    d_offsets_dp: np.ndarray,
    t_s: np.ndarray,
    *,
    pattern: StepPattern | None = None,
    fd_step: float = 1e-4,
    central: bool = False,
) -> ReferenceSensitivity:
    """dw_d/dp, dwd_d/dp at the sample times `t_s` (n,) of the pattern `pattern_of(p)`.

    Args:
        pattern_of: p -> the step's pattern (`traj` of the parameterised step).
        p: Parameter set (m,).
        d_offsets_dp: d [dz1..3, dy1..3] / dp (6, m), see :func:`movement_jacobian`.
        t_s: Sample times [s] (the prediction grid without its end point).
        pattern: `pattern_of(p)` if already built.
        fd_step: Finite-difference step of the CoM rows (parameter units).
        central: Central instead of forward differences for the CoM rows (2m patterns).
    """
    p = np.asarray(p, float)
    m, n = p.size, t_s.size
    pattern = pattern if pattern is not None else pattern_of(p)
    d_pos = np.zeros((n, 9, m))
    d_vel = np.zeros((n, 18, m))
    # CoM rows: finite differences of the pattern
    base = None if central else pattern.sample(t_s)
    for j in range(m):
        e = np.zeros(m)
        e[j] = fd_step
        plus = pattern_of(p + e).sample(t_s)
        minus = pattern_of(p - e).sample(t_s) if central else base
        scale = 1.0 / (2.0 * fd_step if central else fd_step)
        d_pos[:, 0:3, j] = (plus.com_pos_m - minus.com_pos_m) * scale
        d_vel[:, 0:3, j] = (plus.com_vel_mps - minus.com_vel_mps) * scale
    # swing rows: the spline is linear in the offsets
    if pattern.swing_foot is not None and pattern.steps:
        k = FEET.index(pattern.swing_foot)
        t0, t1 = pattern.t_swing_start_s, pattern.t_end_s
        sel = np.flatnonzero((t_s >= t0) & (t_s < t1))
        if sel.size:
            swing = SwingFootTrajectory(
                _foot_pose(pattern.state.feet[pattern.swing_foot]),
                _foot_pose(pattern.steps[0].foothold),
                t1 - t0,
                t_s[sel] - t0,
            )
            d_pos[sel, 3 + 3 * k : 6 + 3 * k] = swing.dpos_doffsets @ d_offsets_dp
            d_vel[sel, 6 + 6 * k : 9 + 6 * k] = swing.dvel_doffsets @ d_offsets_dp
    return ReferenceSensitivity(d_pos, d_vel)


# ------------------------------------------------------------------------------ results
@dataclass
class SensitivityResult:
    """The prediction's cost and its gradient.

    Attributes:
        cost: H_opt, equal to `Predictor.predict(q0, pattern).cost`.
        grad: dH_opt/dp (m,).
        q: Configurations (n + 1, nq).
        dq_dp: Tangent-space sensitivities dq_i/dp (n + 1, nv, m).
        n_active: Active collision pairs (self + environment) per integration step (n,).
        active_pairs: The active pairs' indices per step (tuples, for checks of the set).
        degenerate_pairs: Pair evaluations with parallel closest features (min-norm sliding).
        approximate_pairs: Pair evaluations with a shape whose witness motion is not modelled.
        singular: The integration stopped on a singular task-space system.
        wall_time_s: Wall time of the pass [s].
    """

    cost: float
    grad: np.ndarray
    q: np.ndarray
    dq_dp: np.ndarray
    n_active: np.ndarray
    active_pairs: list
    degenerate_pairs: int
    approximate_pairs: int
    singular: bool
    wall_time_s: float


@dataclass
class _Pair:
    """One active pair's data for the derivatives (copied out of a DistanceResult)."""

    distance_m: float
    normal: np.ndarray  # (3,) unit, object 1 -> object 2
    J_d: np.ndarray  # (nv,)
    c: tuple  # core witness points (3,) per side
    U: tuple  # closest features' directions (3, k) per side
    joint: tuple  # parent joints
    support: tuple  # (nv,) 0/1 masks
    exact: bool
    index: int = -1  # pair index in the collision model
    degenerate: bool = False


# ------------------------------------------------------------------------------ the pass
class ForwardSensitivity:
    """Eq. (15) next to the prediction of `predictor` (same law instance, own derivative data).

    The law is the predictor's: a pass runs it exactly as `Predictor.predict` does.
    """

    def __init__(self, predictor: Predictor):
        self.predictor = predictor
        law = self.law = predictor.law
        m = self.model = law.model
        self.data = m.createData()  # kinematic time variations (law.data keeps the values)
        self.mass_kg = float(pin.computeTotalMass(m))
        held = np.zeros(m.nv, bool)
        held[:6] = True
        held[law._held_dofs] = True
        self._g_mask = (~held).astype(float)  # the law zeroes grad H_y on base and held dofs
        self._J_mask = np.ones(m.nv)
        self._J_mask[law._held_dofs] = 0.0  # the law zeroes the held joints' columns
        self._support = np.zeros((m.njoints, m.nv))
        for j in range(1, m.njoints):
            for s in m.supports[j]:
                if s > 0:
                    iv, nv_s = m.joints[s].idx_v, m.joints[s].nv
                    self._support[j, iv : iv + nv_s] = 1.0
        col = law.collision
        if col is not None:
            self._self_mask = col.pair_mask("self")
            self._env_masks = [col.pair_mask("env", side=foot) for foot in FEET]
            self.degenerate = 0
            self.approximate = 0

    # -------------------------------------------------------------------------- collision
    def _pairs(self, res, gd) -> list[_Pair]:
        """Copy a DistanceResult (views into shared buffers) with the features of each pair."""
        col = self.law.collision
        gm = col.geom_model
        out = []
        for i, p in enumerate(res.pair_index.tolist()):
            cp = gm.collisionPairs[p]
            n = np.array(res.normal[i], float)
            n /= np.linalg.norm(n)
            c, U, joint, exact = [], [], [], True
            for side, g in enumerate((cp.first, cp.second)):
                obj = gm.geometryObjects[g]
                out_normal = n if side == 0 else -n
                pt = np.array(res.p1[i] if side == 0 else res.p2[i], float)
                ci, Ui, ok = _core_feature(obj.geometry, gd.oMg[g], pt, out_normal)
                c.append(ci)
                U.append(Ui)
                joint.append(obj.parentJoint)
                exact &= ok
            out.append(
                _Pair(
                    float(res.distance_m[i]),
                    n,
                    np.array(res.J_d[i], float),
                    tuple(c),
                    tuple(U),
                    tuple(joint),
                    (self._support[joint[0]], self._support[joint[1]]),
                    exact,
                    p,
                )
            )
        return out

    def _pair_motion(self, pair: _Pair, dq: np.ndarray, J_world: np.ndarray, dJ_world):
        """dJ_d (nv, m) of one pair along the directions dq (nv, m); dJ_world: (m, 6, nv)."""
        n = pair.normal
        c1, c2 = pair.c
        U1, U2 = pair.U
        s1, s2 = pair.support
        # rigid motion of the body-fixed points at c1, c2 and the links' rotations
        tw1 = (J_world * s1) @ dq  # (6, m) world twists of link 1 (at the origin)
        tw2 = (J_world * s2) @ dq
        v1 = tw1[:3] + _cross(tw1[3:], c1[:, None])  # (3, m)
        v2 = tw2[:3] + _cross(tw2[3:], c2[:, None])
        delta = c2 - c1
        D = float(n @ delta)
        rel = v2 - v1
        W = np.hstack([U1, U2])  # (3, k1 + k2)
        k1 = U1.shape[1]
        if W.shape[1]:
            b = np.vstack(
                [U1.T @ _cross(delta[:, None], tw1[3:]), U2.T @ _cross(delta[:, None], tw2[3:])]
            )  # (k, m)
            G = W.T @ W
            rhs = -b - W.T @ rel
            ev = np.linalg.eigvalsh(G)
            if ev[0] < 1e-8 * ev[-1]:  # parallel features: the witness point is not unique
                pair.degenerate = True
                s = np.linalg.lstsq(G, rhs, rcond=1e-8)[0]
            else:
                s = np.linalg.solve(G, rhs)
            ddelta = rel + W @ s
            dc1 = v1 - U1 @ s[:k1]
            dc2 = v2 + U2 @ s[k1:]
        else:
            ddelta, dc1, dc2 = rel, v1, v2
        if D > 1e-9:
            dn = (ddelta - np.outer(n, n @ ddelta)) / D
        else:
            dn = np.zeros_like(ddelta)
        nn = n[:, None]
        # d [n; c x n] per side (6, m), then through the Jacobian and its variation
        w1 = -np.vstack([dn, _cross(dc1, nn) + _cross(c1[:, None], dn)])
        w2 = np.vstack([dn, _cross(dc2, nn) + _cross(c2[:, None], dn)])
        out = (J_world.T @ w1) * s1[:, None] + (J_world.T @ w2) * s2[:, None]
        a1 = -np.r_[n, np.cross(c1, n)]
        a2 = np.r_[n, np.cross(c2, n)]
        out += np.einsum("jan,a->nj", dJ_world, a1) * s1[:, None]
        out += np.einsum("jan,a->nj", dJ_world, a2) * s2[:, None]
        return out

    # -------------------------------------------------------------------------- building block
    def velocity_tangent(
        self,
        q: np.ndarray,
        ref: TaskReference,
        before: dict,
        dq: np.ndarray,
        d_offset: np.ndarray,
        d_rate_prev: np.ndarray,
        d_v_prev: np.ndarray,
        d_pos: np.ndarray,
        d_vel: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, list]:
        """dv (nv, m) and d offset_rate (6, m) of `law.velocity(q, ref)`, called just before.

        Args:
            q: The configuration of that call (nq,).
            ref: The reference w_d of that call.
            before: `self.capture()` taken just before that call (state the call consumed).
            dq: Tangent-space directions of q (nv, m).
            d_offset, d_rate_prev: Directions of the offset and of the previous rate (6, m)
                (the offset after the law's reset at a new swing).
            d_v_prev: Direction of v_prev (nv, m).
            d_pos, d_vel: Directions of ref.pos (9, m) and ref.vel (18, m).

        Returns:
            dv, d offset_rate, and the active pairs (for the cost's collision term).
        """
        law, cfg, model, dd = self.law, self.law.config, self.model, self.data
        m = dq.shape[1]
        nv = model.nv
        J = law.J  # (18, nv), held columns zero
        d_a = cfg.activation_distance_m
        k = ref.swing
        offset = law.offset  # the offset this call used (after a reset)
        use_offset = k >= 0 and bool(offset.any())

        # ---- kinematic time variations along each direction
        dJ = np.empty((m, 18, nv))
        dJw = np.empty((m, 6, nv))
        dAz = np.empty((m, nv))
        for j in range(m):
            pin.computeJointJacobiansTimeVariation(model, dd, q, dq[:, j])
            dJw[j] = dd.dJ
            dJ[j, 3:6] = pin.getFrameJacobianTimeVariation(
                model, dd, law.torso_frame, pin.LOCAL_WORLD_ALIGNED
            )[3:]
            for f, fid in enumerate(law.sole_frames):
                dJ[j, 6 + 6 * f : 12 + 6 * f] = pin.getFrameJacobianTimeVariation(
                    model, dd, fid, pin.LOCAL_WORLD_ALIGNED
                )
            dAg = pin.computeCentroidalMapTimeVariation(model, dd, q, dq[:, j])
            A_lin = dd.Ag[:3]  # m J_com
            dJ[j, 0:3] = dAg[:3] / self.mass_kg
            # pinocchio's dAg is exact in the product dAg dq only: the angular rows miss
            # -[v_com]x A_lin (which vanishes times dq); the matrix derivative needs it
            v_com = (A_lin @ dq[:, j]) / self.mass_kg
            dAz[j] = dAg[5] - (v_com[0] * A_lin[1] - v_com[1] * A_lin[0])
        dJ *= self._J_mask
        A_z = dd.Ag[5].copy()
        J_world = law.data.J

        # ---- the tracked reference w and its derivative
        wref = law._ref
        dpos = d_pos.copy()
        dvel = d_vel.copy()
        dth = np.zeros((3, 3, m))  # world rotation increments of torso, left, right
        if use_offset:
            beta, dbeta = law._blend(ref.swing_phase, ref.swing_duration_s)
            dpos[3 + 3 * k : 6 + 3 * k] += beta * d_offset[:3]
            a = beta * offset[3:]
            Jl = pin.exp3(a) @ pin.Jexp3(a)  # left Jacobian of SO(3)
            dth[1 + k] = beta * (Jl @ d_offset[3:])
            rows = slice(6 + 6 * k, 12 + 6 * k)
            dvel[rows] += beta * d_rate_prev + dbeta * d_offset

        # ---- task error
        Jdq = J @ dq  # (18, m)
        de = np.empty((18, m))
        de[0:3] = dpos[0:3] - Jdq[0:3]
        de[6:9] = dpos[3:6] - Jdq[6:9]
        de[12:15] = dpos[6:9] - Jdq[12:15]
        oMf = law.data.oMf
        frames = (law.torso_frame, *law.sole_frames)
        eye = np.eye(3)
        for r, (fid, row) in enumerate(zip(frames, (3, 9, 15), strict=True)):
            Re = wref.rot[r] @ oMf[fid].rotation.T
            tr = np.trace(Re)
            de[row : row + 3] = 0.5 * ((tr * eye - Re) @ dth[r]) - 0.5 * (
                (tr * eye - Re.T) @ Jdq[row : row + 3]
            )
        dxd = cfg.k_task_per_s * de + dvel

        # ---- nullspace gradient (before the law's mask)
        v_prev = before["v_prev"]
        dg = np.zeros((nv, m))
        dg[6:] = law._jl_gain[:, None] * dq[6:]
        if cfg.k_angular_momentum > 0.0:
            L = float(A_z @ v_prev)
            dL = dAz @ v_prev + A_z @ d_v_prev  # (m,)
            dg += cfg.k_angular_momentum * (dAz.T * L + np.outer(A_z, dL))
        pairs_out = []
        d_rate = np.zeros((6, m))
        if law.collision is not None:
            self_pairs, env_pairs = before["self_pairs"], before["env_pairs"]
            for pair in self_pairs:
                w = (d_a - pair.distance_m) / d_a**2
                dd_s = pair.J_d @ dq  # (m,)
                dJd = self._pair_motion(pair, dq, J_world, dJw)
                dg -= (2.0 * cfg.k_self_collision) * (np.outer(pair.J_d, -dd_s / d_a**2) + w * dJd)
                self._count(pair)
            pairs_out += self_pairs
            if k >= 0 and cfg.avoidance and env_pairs:
                grad = np.zeros(nv)
                dgrad = np.zeros((nv, m))
                for pair in env_pairs:
                    w = (d_a - pair.distance_m) / d_a**2
                    grad -= 2.0 * w * pair.J_d
                    dd_e = pair.J_d @ dq
                    dJd = self._pair_motion(pair, dq, J_world, dJw)
                    dgrad -= 2.0 * (np.outer(pair.J_d, -dd_e / d_a**2) + w * dJd)
                    self._count(pair)
                pairs_out += env_pairs
                rows = slice(6 + 6 * k, 12 + 6 * k)
                J_sw = J[rows]
                N = J_sw @ J_sw.T + cfg.damping**2 * np.eye(6)
                Nf = cho_factor(N)
                x = cho_solve(Nf, J_sw @ grad)
                dJ_sw = dJ[:, rows]  # (m, 6, nv)
                dc = np.einsum("jan,n->aj", dJ_sw, grad) + J_sw @ dgrad
                dN = np.einsum("jan,bn->jab", dJ_sw, J_sw)
                dN = dN + dN.transpose(0, 2, 1)
                d_rate -= cfg.k_avoid_m2_per_s * cho_solve(Nf, dc - np.einsum("jab,b->aj", dN, x))
            if k >= 0:
                d_rate -= d_offset / cfg.offset_return_s
        dg *= self._g_mask[:, None]

        # ---- the damped pseudo-inverse
        g = law.grad_h
        Mf = cho_factor(J @ J.T + cfg.damping**2 * np.eye(18))
        y = cho_solve(Mf, law.xd + J @ g)
        Jty = np.einsum("jan,a->nj", dJ, y)  # dJ^T y (nv, m)
        db = dxd + np.einsum("jan,n->aj", dJ, g) + J @ dg
        dMy = np.einsum("jan,n->aj", dJ, J.T @ y) + J @ Jty  # (dJ J^T + J dJ^T) y
        dy = cho_solve(Mf, db - dMy)
        dv = Jty + J.T @ dy - dg
        return dv, d_rate, pairs_out

    def _count(self, pair: _Pair) -> None:
        self.degenerate += int(pair.degenerate)
        self.approximate += int(not pair.exact)

    def capture(self, q: np.ndarray, ref: TaskReference) -> dict:
        """The state a `law.velocity(q, ref)` call consumes (take it just before the call)."""
        law = self.law
        reset = ref.swing != law._offset_swing or ref.swing_phase < law._offset_phase
        return {"v_prev": law.v_prev.copy(), "reset": reset, "rate_prev": law.offset_rate.copy()}

    def distances(self, q: np.ndarray, ref: TaskReference, before: dict) -> None:
        """Copy the active pairs of the last `law.velocity` call into `before` (self, env).

        The law makes one distance call per tick for the self pairs and the swing leg's
        environment pairs (`law.distances`, views into the collision model's buffers).
        """
        law = self.law
        col = law.collision
        before["env_pairs"], before["self_pairs"] = [], []
        if col is None:
            return
        cfg = law.config
        env_on = ref.swing >= 0 and cfg.avoidance
        asked = np.zeros(col.n_pairs, bool)
        if cfg.self_collision:
            asked |= self._self_mask
        if env_on:
            asked |= self._env_masks[ref.swing]
        if not asked.any():
            return  # the law made no call; law.distances is an older result
        pairs = self._pairs(law.distances, col.geom_data)
        for pair in pairs:
            key = "self_pairs" if self._self_mask[pair.index] else "env_pairs"
            before[key].append(pair)

    # -------------------------------------------------------------------------- eq. (15)
    def run(self, q0: np.ndarray, pattern: StepPattern, d_ref: ReferenceSensitivity):
        """The prediction of `pattern` from q0 with dH_opt/dp (see :class:`SensitivityResult`)."""
        t_wall = time.perf_counter()
        pr, law = self.predictor, self.law
        cfg, model = pr.config, self.model
        nv = model.nv
        m = d_ref.d_pos.shape[2]
        t = time_grid(pattern.t_start_s, pattern.t_end_s, cfg.dt_s)
        samples = pattern.sample(t[:-1])
        n = t.size - 1
        q = np.empty((n + 1, model.nq))
        q[0] = q0
        Q = np.zeros((n + 1, nv, m))
        Off = np.zeros((6, m))  # d offset / dp
        R = np.zeros((6, m))  # d offset_rate (previous call) / dp
        V = np.zeros((nv, m))  # d v_prev / dp
        ref = TaskReference()
        law.reset()
        self.degenerate = self.approximate = 0
        c_qd = c_jl = c_coll = 0.0
        g_qd = np.zeros(m)
        g_jl = np.zeros(m)
        g_coll = np.zeros(m)
        jv, jq = pr._active_joint_v, pr._active_joint_q
        n_active = np.zeros(n, int)
        active_pairs = []
        d_a = law.config.activation_distance_m
        singular = False
        for i in range(n):
            dt = t[i + 1] - t[i]
            fill_reference(samples, i, ref)
            before = self.capture(q[i], ref)
            try:
                v = law.velocity(q[i], ref)
            except np.linalg.LinAlgError:
                singular = True
                q[i + 1 :] = q[i]
                Q[i + 1 :] = Q[i]
                break
            self.distances(q[i], ref, before)
            if before["reset"]:
                Off[:] = 0.0
            dv, d_rate, pairs = self.velocity_tangent(
                q[i], ref, before, Q[i], Off, R, V, d_ref.d_pos[i], d_ref.d_vel[i]
            )
            # cost of this step (as Predictor.predict sums it)
            qd = v[jv]
            c_qd += dt * float(qd @ qd)
            g_qd += 2.0 * dt * (qd @ dv[jv])
            dqa = q[i, jq] - pr._q_c
            c_jl += dt * float(np.sum(dqa * dqa * pr._inv_range2))
            g_jl += 2.0 * dt * ((dqa * pr._inv_range2) @ Q[i, jv])
            c_coll += dt * law.h_coll
            for pair in pairs:
                g_coll += dt * (-2.0 * (d_a - pair.distance_m) / d_a**2) * (pair.J_d @ Q[i])
            n_active[i] = len(pairs)
            active_pairs.append(tuple(sorted(pair.index for pair in pairs)))
            # the rest of ControlLaw.step: offset and configuration
            if ref.swing >= 0:
                law.offset += dt * law.offset_rate
                Off = Off + dt * d_rate
            else:
                law.offset[:] = 0.0
                Off = np.zeros((6, m))
            if law.collision is not None:
                R = d_rate
            V = dv
            step = v * dt
            q[i + 1] = pin.integrate(model, q[i], step)
            Jq = pin.dIntegrate(model, q[i], step, pin.ARG0)
            Jv = pin.dIntegrate(model, q[i], step, pin.ARG1)
            Q[i + 1] = Jq @ Q[i] + dt * (Jv @ dv)
        cost = cfg.c_q * (c_qd + cfg.c_jl * c_jl + cfg.c_coll * c_coll)
        grad = cfg.c_q * (g_qd + cfg.c_jl * g_jl + cfg.c_coll * g_coll)
        return SensitivityResult(
            cost=float(cost),
            grad=grad,
            q=q,
            dq_dp=Q,
            n_active=n_active,
            active_pairs=active_pairs,
            degenerate_pairs=self.degenerate,
            approximate_pairs=self.approximate,
            singular=singular,
            wall_time_s=time.perf_counter() - t_wall,
        )


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Column-wise cross products of (3, k) arrays (broadcasting k)."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _core_feature(shape, M: pin.SE3, point: np.ndarray, out_normal: np.ndarray):
    """Core witness point c (3,), closest-feature directions U (3, k) and exactness.

    `point` is the witness point on the shape's surface, `out_normal` the unit normal out of
    the shape towards the other one; c = point - r out_normal with r the swept radius.
    """
    R, o = M.rotation, M.translation
    empty = np.zeros((3, 0))
    if isinstance(shape, coal.Sphere):
        return o.copy(), empty, True
    if isinstance(shape, coal.Capsule):
        c = point - shape.radius * out_normal
        z = float(R[:, 2] @ (c - o))
        if abs(z) < shape.halfLength - FEATURE_TOL_M:
            return c, R[:, 2:3].copy(), True
        return o + np.sign(z) * shape.halfLength * R[:, 2], empty, True
    if isinstance(shape, coal.Box):
        r = shape.getSweptSphereRadius()
        c = point - r * out_normal
        local = R.T @ (c - o)
        free = np.abs(np.abs(local) - shape.halfSide) > FEATURE_TOL_M
        if free.all():  # inside the core: penetration, no face identified
            return c, empty, False
        return c, R[:, free].copy(), True
    return point.copy(), empty, False


def cost_gradient(
    sensitivity: ForwardSensitivity,
    q0: np.ndarray,
    pattern_of: Callable[[np.ndarray], StepPattern],
    apply: Callable[[np.ndarray], StepParams],
    p: np.ndarray,
    *,
    fd_step: float = 1e-4,
    central: bool = False,
) -> SensitivityResult:
    """H_opt(p) and dH_opt/dp of the prediction of `pattern_of(p)` from q0.

    Args:
        sensitivity: The pass, on the predictor whose cost is differentiated.
        q0: Initial configuration (nq,).
        pattern_of: p -> the step's pattern (`traj` of the parameterised step).
        apply: p -> the step's `StepParams` (the parameterisation), for the offsets' map.
        p: Parameter set (m,).
        fd_step, central: Finite differences of the CoM rows, see
            :func:`reference_sensitivity`.
    """
    t_wall = time.perf_counter()
    p = np.asarray(p, float)
    pattern = pattern_of(p)
    dt = sensitivity.predictor.config.dt_s
    t = time_grid(pattern.t_start_s, pattern.t_end_s, dt)
    d_ref = reference_sensitivity(
        pattern_of,
        p,
        movement_jacobian(apply, p),
        t[:-1],
        pattern=pattern,
        fd_step=fd_step,
        central=central,
    )
    res = sensitivity.run(q0, pattern, d_ref)
    res.wall_time_s = time.perf_counter() - t_wall
    return res
