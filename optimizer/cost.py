"""The predicted cost of a step, paper eq. (3), and its derivative along the sensitivities.

    H_opt = c_q sum_i dt_i (qd_i^T qd_i + c_jl H_jl,i + c_coll H_coll,i)           (3)

qd: the actuated (not held) joints' rates of the control law; H_jl,i = sum_j
((q_i,j - q_c,j) / (q_max,j - q_min,j))^2 over the same joints (q_c: the law's nominal
posture); H_coll,i: the collision potentials sum (d_a - d)^2 / d_a^2 of the pairs the law
found inside the activation distance d_a (environment, upper body, self), `ControlLaw.h_coll`.

Written once: the prediction sums it after its rollout (:meth:`StepCost.add_rollout`, one
compiled loop in :meth:`StepCost.add`'s order and arithmetic), the forward sensitivities
(`optimizer/sensitivity.py`) add its derivative (:meth:`StepCost.add_gradient`) at the same
steps, so that value and gradient cannot drift apart.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from robot.control_law import ControlLaw
from robot.numeric_kernels import pairwise_sum


@njit(cache=True)
def rollout_cost_sums(dt_s, v, q, h_coll, joint_v, joint_q, nominal_q, inv_range2, sums):
    """StepCost.add over steps 0..n-1 (dt_s (n,), v (n, nv), q (n, nq), h_coll (n,)) into
    sums (qd, joint_limit, collision), step by step in its order (numpy's dot and sum)."""
    for i in range(dt_s.size):
        qd = v[i][joint_v]
        sums[0] += dt_s[i] * np.dot(qd, qd)
        dq = q[i][joint_q] - nominal_q
        sums[1] += dt_s[i] * pairwise_sum(dq * dq * inv_range2)
        sums[2] += dt_s[i] * h_coll[i]


class StepCost:
    """Accumulates eq. (3) (and optionally dH_opt/dp) over one rollout.

    Args:
        law: The prediction's control law (its active joints and nominal posture).
        c_q, c_jl, c_coll: The weights of eq. (3).

    Attributes:
        joint_v: v indices of the actuated joints (k,).
        joint_q: q indices of the same joints (k,).
        nominal_q: q_c of those joints [rad] (k,).
        inv_range2: 1 / (q_max - q_min)^2 of those joints [1/rad^2] (k,).
    """

    def __init__(self, law: ControlLaw, c_q: float, c_jl: float, c_coll: float):
        m = law.model
        joints = law.active_dofs[law.active_dofs >= 6] - 6
        self.joint_v = law.active_dofs[law.active_dofs >= 6]
        self.joint_q = 7 + joints
        self.nominal_q = law.nominal_posture[joints]
        lo, hi = m.lowerPositionLimit[7:], m.upperPositionLimit[7:]
        self.inv_range2 = 1.0 / (hi - lo)[joints] ** 2
        self.c_q, self.c_jl, self.c_coll = c_q, c_jl, c_coll
        self.qd = self.joint_limit = self.collision = 0.0
        self.grad_qd = self.grad_joint_limit = self.grad_collision = np.zeros(0)
        # compile (or load) the kernel now, not in the first prediction's budget
        nv, nq = m.nv, m.nq
        self.add_rollout(np.zeros(1), np.zeros((1, nv)), np.zeros((1, nq)), np.zeros(1))
        self.reset()

    def reset(self, n_params: int = 0) -> None:
        """Zero the sums (and the gradient's, of n_params parameters)."""
        self.qd = self.joint_limit = self.collision = 0.0
        self.grad_qd = np.zeros(n_params)
        self.grad_joint_limit = np.zeros(n_params)
        self.grad_collision = np.zeros(n_params)

    def add(self, dt_s: float, v: np.ndarray, q: np.ndarray, h_coll: float) -> None:
        """Step i's terms: dt [s], the law's qd (nv,) at q_i (nq,), its H_coll."""
        qd = v[self.joint_v]
        self.qd += dt_s * float(qd @ qd)
        dq = q[self.joint_q] - self.nominal_q
        self.joint_limit += dt_s * float(np.sum(dq * dq * self.inv_range2))
        self.collision += dt_s * h_coll

    def add_rollout(
        self, dt_s: np.ndarray, v: np.ndarray, q: np.ndarray, h_coll: np.ndarray
    ) -> None:
        """:meth:`add` of steps 0..n-1 at once: dt (n,) [s], qd (n, nv), q_i (n, nq) and
        H_coll (n,) of each (compiled; the same sums to the bit)."""
        sums = np.array([self.qd, self.joint_limit, self.collision])
        rollout_cost_sums(dt_s, v, q, h_coll, self.joint_v, self.joint_q, self.nominal_q,
                      self.inv_range2, sums)  # fmt: skip
        self.qd, self.joint_limit, self.collision = sums.tolist()

    def add_gradient(
        self,
        dt_s: float,
        v: np.ndarray,
        dv: np.ndarray,
        q: np.ndarray,
        dq: np.ndarray,
        d_h_coll: np.ndarray,
    ) -> None:
        """Step i's derivative terms.

        Args:
            dt_s: The step [s].
            v, dv: qd (nv,) and dqd/dp (nv, m).
            q, dq: q_i (nq,) and its tangent-space sensitivity dq_i/dp (nv, m).
            d_h_coll: dH_coll,i/dp (m,).
        """
        qd = v[self.joint_v]
        self.grad_qd += 2.0 * dt_s * (qd @ dv[self.joint_v])
        dqa = q[self.joint_q] - self.nominal_q
        self.grad_joint_limit += 2.0 * dt_s * ((dqa * self.inv_range2) @ dq[self.joint_v])
        self.grad_collision += dt_s * d_h_coll

    def value(self) -> float:
        """H_opt of the steps added."""
        return float(
            self.c_q * (self.qd + self.c_jl * self.joint_limit + self.c_coll * self.collision)
        )

    def gradient(self) -> np.ndarray:
        """dH_opt/dp (m,) of the steps added."""
        return self.c_q * (
            self.grad_qd + self.c_jl * self.grad_joint_limit + self.c_coll * self.grad_collision
        )

    def terms(self) -> dict:
        """The unweighted sums: {"qd", "joint_limit", "collision"}."""
        return {"qd": self.qd, "joint_limit": self.joint_limit, "collision": self.collision}
