"""Predictive kinematic evaluation of one step (paper Sec. III-A/B, eqs. 3 and 13-14).

The step's pattern is integrated with forward Euler at 6 x the control cycle (9 ms) with
the very control law the controller runs (`ControlLaw.step`: eq. 10 with the nullspace
criteria, eqs. 11-12 collision avoidance), from the planned state at the end of the
previous step. The prediction returns the cost

    H_opt = c_q sum_i dt_i (qd_i^T qd_i + c_jl H_jl,i + c_coll H_coll,i)           (3)

(qd: the actuated joints' rates; H_jl: the joint-limit criterion of the control law;
H_coll: the collision potentials, environment and self, inside the activation distance)
and a feasibility verdict with its reason: joint limits (with a margin), collision with the
environment, self-collision, task error or singularity.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from optimizer.rollout import fill_reference, time_grid
from planner.walking_pattern import StepPattern
from robot.control_law import ControlLaw, TaskReference
from robot.model import JOINT_NAMES

REASONS = ("feasible", "joint_limit", "collision", "self_collision", "task_error", "singularity")


@dataclass(frozen=True)
class PredictionConfig:
    """Integration step and the cost's weights.

    Attributes:
        dt_s: Integration step [s] (6 x the 1.5 ms control cycle).
        c_q: Overall weight c_q of eq. (3).
        c_jl: Weight of the joint-limit cost.
        c_coll: Weight of the collision cost.
        joint_margin_rad: Joints must stay this far inside their ranges [rad] (the robot's
            own controller keeps 5 degrees inside the measured ranges...
        shoulder_adduction_margin_rad: ... and 2 degrees for shoulder adduction [rad].
        max_task_error_m: Largest tolerated task error (position rows) [m].
    """

    dt_s: float = 0.009
    c_q: float = 1.0
    c_jl: float = 10.0
    c_coll: float = 10.0
    joint_margin_rad: float = math.radians(5.0)
    shoulder_adduction_margin_rad: float = math.radians(2.0)
    max_task_error_m: float = 0.01

    def __post_init__(self) -> None:
        if not self.dt_s > 0:
            raise ValueError(f"dt_s must be > 0, got {self.dt_s}")


@dataclass
class Prediction:
    """The predicted step."""

    t_s: np.ndarray  # (n + 1,)
    q: np.ndarray  # (n + 1, nq)
    cost: float
    feasible: bool
    reason: str
    min_env_distance_m: np.ndarray  # (n,) per integration step (inf: nothing near)
    min_self_distance_m: np.ndarray  # (n,)
    com_m: np.ndarray  # (n, 3) predicted CoM
    soles_m: np.ndarray  # (n, 2, 3) predicted sole positions
    wall_time_s: float
    cost_terms: dict = field(default_factory=dict)


class Predictor:
    """Integrates one step with its own control-law instance (own pinocchio data)."""

    def __init__(self, law: ControlLaw, config: PredictionConfig = PredictionConfig()):
        self.law = law
        self.config = config
        m = law.model
        active_joints = law.active_dofs[law.active_dofs >= 6] - 6
        self._active_joint_v = law.active_dofs[law.active_dofs >= 6]
        lo, hi = m.lowerPositionLimit[7:], m.upperPositionLimit[7:]
        margin = np.array(
            [
                config.shoulder_adduction_margin_rad
                if name.endswith("shoulder_adduction")
                else config.joint_margin_rad
                for name in JOINT_NAMES
            ]
        )[active_joints]
        self._lo = lo[active_joints] + margin
        self._hi = hi[active_joints] - margin
        self._active_joint_q = 7 + active_joints
        self._q_c = law._q_mid[active_joints]
        self._inv_range2 = 1.0 / (hi - lo)[active_joints] ** 2

    @property
    def active_joint_names(self) -> list[str]:
        """Names of the joints the verdict checks, in the order of :meth:`joint_excess_rad`."""
        return [JOINT_NAMES[i] for i in self._active_joint_q - 7]

    def joint_excess_rad(self, q: np.ndarray) -> np.ndarray:
        """How far each checked joint goes past its range less the margin over the
        configurations q (n, nq) [rad] (negative: how far inside it stays)."""
        qa = q[:, self._active_joint_q]
        return np.maximum(qa - self._hi, self._lo - qa).max(axis=0)

    def predict(self, q0: np.ndarray, pattern: StepPattern) -> Prediction:
        t0 = time.perf_counter()
        cfg, law = self.config, self.law
        t = time_grid(pattern.t_start_s, pattern.t_end_s, cfg.dt_s)
        samples = pattern.sample(t[:-1])
        n = t.size - 1
        q = np.empty((n + 1, law.model.nq))
        q[0] = q0
        ref = TaskReference()
        law.reset()
        env = np.full(n, np.inf)
        slf = np.full(n, np.inf)
        com = np.empty((n, 3))
        soles = np.empty((n, 2, 3))
        reason = "feasible"
        c_qd = c_jl = c_coll = 0.0
        pos_rows = np.r_[0:3, 6:9, 12:15]
        for i in range(n):
            dt = t[i + 1] - t[i]
            fill_reference(samples, i, ref)
            try:
                q[i + 1] = law.step(q[i], ref, dt)
            except np.linalg.LinAlgError:
                reason = "singularity"
                q[i + 1 :] = q[i]
                break
            v = law.v
            qd = v[self._active_joint_v]
            c_qd += dt * float(qd @ qd)
            dq = q[i, self._active_joint_q] - self._q_c
            c_jl += dt * float(np.sum(dq * dq * self._inv_range2))
            c_coll += dt * law.h_coll
            env[i] = law.min_env_distance_m
            slf[i] = law.min_self_distance_m
            com[i] = law.com_m
            soles[i, 0] = law.data.oMf[law.sole_frames[0]].translation
            soles[i, 1] = law.data.oMf[law.sole_frames[1]].translation
            if reason == "feasible":
                qa = q[i + 1, self._active_joint_q]
                if np.any(qa < self._lo) or np.any(qa > self._hi):
                    reason = "joint_limit"
                elif env[i] < 0.0:
                    reason = "collision"
                elif slf[i] < 0.0:
                    reason = "self_collision"
                elif np.abs(law.error[pos_rows]).max() > cfg.max_task_error_m:
                    reason = "task_error"
        cost = cfg.c_q * (c_qd + cfg.c_jl * c_jl + cfg.c_coll * c_coll)
        return Prediction(
            t_s=t,
            q=q,
            cost=float(cost),
            feasible=reason == "feasible",
            reason=reason,
            min_env_distance_m=env,
            min_self_distance_m=slf,
            com_m=com,
            soles_m=soles,
            wall_time_s=time.perf_counter() - t0,
            cost_terms={"qd": c_qd, "joint_limit": c_jl, "collision": c_coll},
        )
