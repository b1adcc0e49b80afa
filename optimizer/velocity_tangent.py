"""df/dx of one call of the control law: the building block of eq. (15).

State x of one forward-Euler step (everything that one `ControlLaw.velocity` call hands to
the next, see `ControlLaw`):
- q: the configuration; its sensitivity lives in the tangent space (nv rows; a perturbation
  is q (+) dq = pin.integrate(q, dq));
- offset, the swing reference's offset w - w_d (6), zero again at each new swing;
- (offset_rate is the call's own: the tracked reference adds beta * offset_rate of the same
  call to the swing rows of wd);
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
  k A_z (A_z . v_prev) (dA_z and the v_prev sensitivity), the self-collision and the upper
  body's obstacle terms (k_self, k_body);
- the swing leg's environment term in offset_rate: with w_s = (d_a - d_s)/d_a^2,
  dd_s = J_d,s dq and dJ_d,s dq from the witness points' motion (`optimizer/witness.py`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from optimizer.spd_solve import cho_factor, cho_solve
from optimizer.witness import ActivePair, active_pairs, pair_motion
from robot.control_law import ControlLaw, TaskReference
from robot.kinematics import joint_supports


@dataclass
class CallState:
    """What one `law.velocity(q, ref)` call consumed and found.

    Attributes:
        v_prev: The previous call's qd (nv,), taken before the call.
        rate_prev: The previous call's offset_rate (6,), taken before the call.
        reset: The call started a new swing (its offset was set back to zero).
        self_pairs, body_pairs, env_pairs: The call's active pairs: self, upper body against
            an obstacle, swing leg against an obstacle.
    """

    v_prev: np.ndarray
    rate_prev: np.ndarray
    reset: bool
    self_pairs: list[ActivePair] = field(default_factory=list)
    body_pairs: list[ActivePair] = field(default_factory=list)
    env_pairs: list[ActivePair] = field(default_factory=list)

    @property
    def pairs(self) -> list[ActivePair]:
        """All the call's active pairs (the collision cost's)."""
        return self.self_pairs + self.body_pairs + self.env_pairs


@dataclass
class Variations:
    """Kinematic time variations at q along the m directions dq.

    Attributes:
        dJ: Of the task Jacobian (m, 18, nv) (held columns zero).
        dJ_world: Of the WORLD joint Jacobians (m, 6, nv).
        dA_z: Of the centroidal map's z row (m, nv).
        A_z: That row at q (nv,).
    """

    dJ: np.ndarray
    dJ_world: np.ndarray
    dA_z: np.ndarray
    A_z: np.ndarray


class VelocityTangent:
    """Directional derivatives of `law.velocity` (module docstring); own pinocchio data."""

    def __init__(self, law: ControlLaw):
        self.law = law
        m = self.model = law.model
        self.data = m.createData()  # kinematic time variations (law.data keeps the values)
        self.mass_kg = float(pin.computeTotalMass(m))
        held = np.zeros(m.nv, bool)
        held[:6] = True
        held[law.held_dofs] = True
        self.g_mask = (~held).astype(float)  # the law zeroes grad H_y on base and held dofs
        self.J_mask = np.ones(m.nv)
        self.J_mask[law.held_dofs] = 0.0  # the law zeroes the held joints' columns
        self.support = joint_supports(m)
        # the damped systems' constant terms, built once (the same doubles every call)
        self._lam2_6 = law.config.damping**2 * np.eye(6)
        self._lam2_18 = law.config.damping**2 * np.eye(18)
        self._eye3 = np.eye(3)
        self.degenerate = 0
        self.approximate = 0

    # ------------------------------------------------------------------ the call's state
    def capture(self, ref: TaskReference) -> CallState:
        """The state a `law.velocity(q, ref)` call consumes (take it just before the call)."""
        law = self.law
        return CallState(law.v_prev.copy(), law.offset_rate.copy(), law.resets_offset(ref))

    def distances(self, ref: TaskReference, state: CallState) -> None:
        """Copy the active pairs of the last `law.velocity` call into `state`.

        The law makes one distance call per tick for the self pairs, the upper body's and the
        swing leg's obstacle pairs (`law.distances`, views into the collision model's
        buffers), or none (`law.pair_mask_for(ref)` None).
        """
        law = self.law
        if law.pair_mask_for(ref) is None:
            return
        col = law.collision
        for pair in active_pairs(law.distances, col.geom_model, col.geom_data, self.support):
            if law.is_self_pair[pair.index]:
                state.self_pairs.append(pair)
            elif law.is_body_pair[pair.index]:
                state.body_pairs.append(pair)
            else:
                state.env_pairs.append(pair)

    # ------------------------------------------------------------------ the pieces
    def variations(self, q: np.ndarray, dq: np.ndarray) -> Variations:
        """The task Jacobian's and the centroidal map's variations along dq (nv, m)."""
        law, model, dd = self.law, self.model, self.data
        m, nv = dq.shape[1], model.nv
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
        dJ *= self.J_mask
        return Variations(dJ, dJw, dAz, dd.Ag[5].copy())

    def tracked_reference(self, ref, d_offset, d_rate, d_pos, d_vel):
        """d pos (9, m), d vel (18, m) and the rotation increments dth (3, 3, m) (torso,
        left, right) of the reference the call tracked, w_d with the offset applied."""
        law = self.law
        k = ref.swing
        offset = law.offset  # the offset this call used (after a reset)
        dpos, dvel = d_pos.copy(), d_vel.copy()
        dth = np.zeros((3, 3, d_pos.shape[1]))
        if k >= 0 and bool(offset.any() or law.offset_rate.any()):
            beta, dbeta = law.blend(ref.swing_phase, ref.swing_duration_s)
            dpos[3 + 3 * k : 6 + 3 * k] += beta * d_offset[:3]
            a = beta * offset[3:]
            Jl = pin.exp3(a) @ pin.Jexp3(a)  # left Jacobian of SO(3)
            dth[1 + k] = beta * (Jl @ d_offset[3:])
            dvel[6 + 6 * k : 12 + 6 * k] += beta * d_rate + dbeta * d_offset
        return dpos, dvel, dth

    def task_rate(self, dq, dpos, dvel, dth) -> np.ndarray:
        """d(K e + wd) (18, m): the task error's and the reference rate's directions."""
        law = self.law
        Jdq = law.J @ dq  # (18, m)
        de = np.empty((18, dq.shape[1]))
        de[0:3] = dpos[0:3] - Jdq[0:3]
        de[6:9] = dpos[3:6] - Jdq[6:9]
        de[12:15] = dpos[6:9] - Jdq[12:15]
        oMf, wref = law.data.oMf, law.tracked_reference
        eye = self._eye3
        frames = (law.torso_frame, *law.sole_frames)
        for r, (fid, row) in enumerate(zip(frames, (3, 9, 15), strict=True)):
            Re = wref.rot[r] @ oMf[fid].rotation.T
            tr = np.trace(Re)
            de[row : row + 3] = 0.5 * ((tr * eye - Re) @ dth[r]) - 0.5 * (
                (tr * eye - Re.T) @ Jdq[row : row + 3]
            )
        return law.config.k_task_per_s * de + dvel

    def nullspace(self, dq, state: CallState, d_v_prev, var: Variations) -> np.ndarray:
        """d grad H_y (nv, m), masked as the law masks it: joint limits and posture, angular
        momentum, self-collision and the upper body's obstacle potential."""
        law = self.law
        cfg = law.config
        dg = np.zeros((law.model.nv, dq.shape[1]))
        dg[6:] = law.joint_limit_gain[:, None] * dq[6:]
        if cfg.k_angular_momentum > 0.0:
            L = float(var.A_z @ state.v_prev)
            dL = var.dA_z @ state.v_prev + var.A_z @ d_v_prev  # (m,)
            dg += cfg.k_angular_momentum * (var.dA_z.T * L + np.outer(var.A_z, dL))
        for pairs, gain in ((state.self_pairs, cfg.k_self_collision),
                            (state.body_pairs, cfg.k_body_collision)):  # fmt: skip
            for pair in pairs:
                dg -= (2.0 * gain) * self.potential_gradient(pair, dq, var)
        dg *= self.g_mask[:, None]
        return dg

    def potential_gradient(
        self, pair: ActivePair, dq, var: Variations, dJd: np.ndarray | None = None
    ) -> np.ndarray:
        """d(w J_d) (nv, m), w = (d_a - d) / d_a^2: the derivative of one pair's gradient of
        1/2 (d_a - d)^2 / d_a^2 (with the sign of grad H: -w J_d); `dJd` (nv, m): the pair's
        d J_d if already computed (:meth:`pair_jacobian_motion`)."""
        d_a = self.law.config.activation_distance_m
        w = (d_a - pair.distance_m) / d_a**2
        dd = pair.J_d @ dq  # (m,)
        if dJd is None:
            dJd = self.pair_jacobian_motion(pair, dq, var)
        return np.outer(pair.J_d, -dd / d_a**2) + w * dJd

    def pair_jacobian_motion(self, pair: ActivePair, dq, var: Variations) -> np.ndarray:
        """d J_d (nv, m) of one pair along dq (`optimizer/witness.py`)."""
        self.degenerate += int(pair.degenerate)
        self.approximate += int(not pair.exact)
        return pair_motion(pair, dq, self.law.data.J, var.dJ_world)

    def offset_rate(self, ref, dq, state: CallState, d_offset, var: Variations) -> np.ndarray:
        """d offset_rate (6, m): the swing leg's avoidance (eqs. 11-12) and the return, through
        the law's implicit factor (I + dt M)^-1 (held constant: its own variation, second
        order in the rate's small size near equilibrium, is left out)."""
        law = self.law
        cfg, k = law.config, ref.swing
        m = dq.shape[1]
        d_rate = np.zeros((6, m))
        if k < 0 or law.collision is None:
            return d_rate
        d_implicit = None  # d(I + dt M) (m, 6, 6)
        if cfg.avoidance and state.env_pairs:
            d_a = cfg.activation_distance_m
            grad = np.zeros(law.model.nv)
            dgrad = np.zeros((law.model.nv, m))
            pairs = state.env_pairs
            J_d = np.array([pair.J_d for pair in pairs])  # (p, nv)
            dJ_d = np.empty((len(pairs), law.model.nv, m))
            for i, pair in enumerate(pairs):
                dJ_d[i] = self.pair_jacobian_motion(pair, dq, var)
                grad -= 2.0 * (d_a - pair.distance_m) / d_a**2 * pair.J_d
                dgrad -= 2.0 * self.potential_gradient(pair, dq, var, dJ_d[i])
            rows = slice(6 + 6 * k, 12 + 6 * k)
            J_sw = law.J[rows]
            Nf = cho_factor(J_sw @ J_sw.T + self._lam2_6)
            x = cho_solve(Nf, J_sw @ grad)
            dJ_sw = var.dJ[:, rows]  # (m, 6, nv)
            dc = np.einsum("jan,n->aj", dJ_sw, grad) + J_sw @ dgrad
            dN = np.einsum("jan,bn->jab", dJ_sw, J_sw)
            dN = dN + dN.transpose(0, 2, 1)
            d_rate -= cfg.k_avoid_m2_per_s * cho_solve(Nf, dc - np.einsum("jab,b->aj", dN, x))
            # the implicit factor's variation: B = N^-1 J_s J_d^T, M_c = c B B^T
            B = cho_solve(Nf, J_sw @ J_d.T)  # (6, p)
            dS = np.einsum("jan,pn->jap", dJ_sw, J_d) + np.einsum("an,pnj->jap", J_sw, dJ_d)
            dB = np.empty((m, 6, len(pairs)))
            for j in range(m):
                dB[j] = cho_solve(Nf, dS[j] - dN[j] @ B)
            c = law.implicit_coupling
            d_implicit = c * (dB @ B.T + B @ dB.transpose(0, 2, 1))
        d_rate -= d_offset / cfg.offset_return_s
        if d_implicit is not None:
            # rate = S^-1 r: d rate = S^-1 (d r - dS rate)
            d_rate -= np.einsum("jab,b->aj", d_implicit, law.offset_rate)
        return np.linalg.solve(law.implicit, d_rate)

    def pseudo_inverse(self, dq, dxd, dg, var: Variations) -> np.ndarray:
        """dv (nv, m) of v = J^T (J J^T + lambda^2 I)^-1 (xd + J g) - g, and of the clamped
        solve when the law clamped joints at their limits (`robot/joint_limits.py`):
        v_f = J_f^T y - g_f, (J_f J_f^T + lambda^2 I) y = xd - J_c v_c + J_f g_f, with
        dv_c = gain_c dq_c."""
        law = self.law
        J, g, dJ = law.J, law.grad_h, var.dJ
        lim = law.limits
        b = law.xd
        db = dxd
        if lim.n_clamped:
            c = lim.clamped
            w = lim.row_weight
            vc = lim.v_clamped[c]
            dvc = lim.gain[c][:, None] * dq[c]  # (n_c, m)
            b = w * (b - J[:, c] @ vc)
            db = w[:, None] * (db - np.einsum("jac,c->aj", dJ[:, :, c], vc) - J[:, c] @ dvc)
            J, g = lim.J_free, lim.g_free  # W J without the clamped columns
            dJ = dJ * w[None, :, None]
            dJ[:, :, c] = 0.0
            dg = dg.copy()
            dg[c] = 0.0
        lam2 = lim.lam2_eye if lim.n_clamped else self._lam2_18
        Mf = cho_factor(J @ J.T + lam2)
        y = cho_solve(Mf, b + J @ g)
        Jty = np.einsum("jan,a->nj", dJ, y)  # dJ^T y (nv, m)
        db = db + np.einsum("jan,n->aj", dJ, g) + J @ dg
        dMy = np.einsum("jan,n->aj", dJ, J.T @ y) + J @ Jty  # (dJ J^T + J dJ^T) y
        dy = cho_solve(Mf, db - dMy)
        dv = Jty + J.T @ dy - dg
        if lim.n_clamped:
            dv[lim.clamped] = dvc
        toe = law.toe_dofs  # prescribed: qd_toe = ... - K q_toe
        dv[toe] = -law.config.k_task_per_s * dq[toe]
        return dv

    # ------------------------------------------------------------------ the whole
    def __call__(self, q, ref, state: CallState, dq, d_offset, d_rate_prev, d_v_prev, d_pos,
                 d_vel) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """dv (nv, m) and d offset_rate (6, m) of `law.velocity(q, ref)`, called just before.

        Args:
            q: The configuration of that call (nq,).
            ref: The reference w_d of that call.
            state: :meth:`capture` before that call, with :meth:`distances` after it.
            dq: Tangent-space directions of q (nv, m).
            d_offset, d_rate_prev: Directions of the offset and of the previous rate (6, m)
                (the offset after the law's reset at a new swing).
            d_v_prev: Direction of v_prev (nv, m).
            d_pos, d_vel: Directions of ref.pos (9, m) and ref.vel (18, m).
        """
        del d_rate_prev  # the law's reference uses the rate of the same call
        var = self.variations(q, dq)
        d_rate = self.offset_rate(ref, dq, state, d_offset, var)
        dpos, dvel, dth = self.tracked_reference(ref, d_offset, d_rate, d_pos, d_vel)
        dxd = self.task_rate(dq, dpos, dvel, dth)
        dg = self.nullspace(dq, state, d_v_prev, var)
        return self.pseudo_inverse(dq, dxd, dg, var), d_rate
