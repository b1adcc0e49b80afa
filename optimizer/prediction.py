"""Predictive kinematic evaluation of one step (paper Sec. III-A/B, eqs. 3 and 13-14).

The step's pattern is integrated with forward Euler at 6 x the control cycle (9 ms) with
the very control law the controller runs (`optimizer/rollout.py`: eq. 10 with the nullspace
criteria, eqs. 11-12 collision avoidance), from the planned state at the end of the
previous step. The prediction returns the cost (`optimizer/cost.py`)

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

from optimizer.cost import StepCost
from optimizer.exceptions import OptimizerError
from optimizer.rollout import Rollout, rollout, time_grid
from planner.walking_pattern import StepPattern
from robot.control_law import ControlLaw, TaskReference
from robot.model import CONTROL_PERIOD_S, JOINT_NAMES

#: Control periods per integration step of the prediction (the paper: six, Sec. IV).
PREDICTION_TICKS = 6
#: The prediction's forward-Euler step [s] (rounded so that it is 0.009 as written).
PREDICTION_DT_S = round(PREDICTION_TICKS * CONTROL_PERIOD_S, 12)

REASONS = ("feasible", "joint_limit", "collision", "self_collision", "task_error", "singularity")


@dataclass(frozen=True)
class PredictionConfig:
    """Integration step and the cost's weights.

    Attributes:
        dt_s: Integration step [s]: PREDICTION_TICKS control periods (9 ms; the paper's six
            times the control cycle, Sec. IV).
        c_q: Overall weight c_q of eq. (3).
        c_jl: Weight of the joint-limit cost.
        c_coll: Weight of the collision cost.
        joint_margin_rad: Joints must stay this far inside their ranges [rad] (the robot's
            own controller keeps 5 degrees inside the measured ranges...
        shoulder_adduction_margin_rad: ... and 2 degrees for shoulder adduction [rad].
        max_task_error_m: Largest tolerated task error (position rows) [m].
    """

    dt_s: float = PREDICTION_DT_S
    c_q: float = 1.0
    c_jl: float = 10.0
    c_coll: float = 10.0
    joint_margin_rad: float = math.radians(5.0)
    shoulder_adduction_margin_rad: float = math.radians(2.0)
    max_task_error_m: float = 0.01

    def __post_init__(self) -> None:
        if not self.dt_s > 0:
            raise OptimizerError(f"dt_s must be > 0, got {self.dt_s}")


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
    #: Per checked joint, the integration steps at which the law clamped it at its margined
    #: bound (only joints clamped at least once).
    clamped_steps: dict = field(default_factory=dict)


class PredictionRecorder:
    """The prediction's side of a rollout (a `RolloutObserver`): the cost of eq. (3) and what
    the verdict and the recording read, per integration step.

    Attributes:
        cost: The cost's sums (`StepCost`), complete after :meth:`finish`.
        env, slf: Smallest environment / self distance per step [m] (n,) (inf: none near).
        com: Predicted CoM per step [m] (n, 3).
        soles: Predicted sole positions per step [m] (n, 2, 3).
    """

    def __init__(self, law: ControlLaw, cost: StepCost, n: int):
        self.law = law
        self.cost = cost
        self.env = np.full(n, np.inf)
        self.slf = np.full(n, np.inf)
        self.com = np.empty((n, 3))
        self.soles = np.empty((n, 2, 3))
        self.clamped = np.zeros((n, law.model.nv), bool)  # joints clamped per step
        self.h_coll = np.zeros(n)  # the law's collision potential per step
        self.steps = 0  # the steps observed (fewer than n when the rollout went singular)
        self._finished = False
        cost.reset()

    def before(self, i: int, q: np.ndarray, ref: TaskReference) -> None:
        del i, q, ref

    def finish(self, run: Rollout) -> None:
        """Add the observed steps' cost terms (eq. 3) to `cost`, once, after the rollout."""
        if self._finished:
            return
        self._finished = True
        k = self.steps
        self.cost.add_rollout(np.diff(run.t_s)[:k], run.v[:k], run.q[:k], self.h_coll[:k])

    def after(self, i: int, q: np.ndarray, ref: TaskReference, v: np.ndarray, dt_s: float) -> None:
        del ref
        law = self.law
        self.h_coll[i] = law.h_coll
        self.steps = i + 1
        self.env[i] = law.min_env_distance_m
        self.slf[i] = law.min_self_distance_m
        self.com[i] = law.com_m
        if law.n_clamped:
            self.clamped[i] = law.limits.clamped
        left, right = law.sole_positions_m  # live views
        soles = self.soles[i]
        soles[0] = left
        soles[1] = right


class Predictor:
    """Integrates one step with its own control-law instance (own pinocchio data)."""

    def __init__(self, law: ControlLaw, config: PredictionConfig = PredictionConfig()):
        self.law = law
        self.config = config
        self.cost = StepCost(law, config.c_q, config.c_jl, config.c_coll)
        m = law.model
        active_joints = self.cost.joint_q - 7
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
        self._active_joint_q = self.cost.joint_q

    @property
    def active_joint_names(self) -> list[str]:
        """Names of the joints the verdict checks, in the order of :meth:`joint_excess_rad`."""
        return [JOINT_NAMES[i] for i in self._active_joint_q - 7]

    def joint_excess_rad(self, q: np.ndarray) -> np.ndarray:
        """How far each checked joint goes past its range less the margin over the
        configurations q (n, nq) [rad] (negative: how far inside it stays)."""
        qa = q[:, self._active_joint_q]
        return np.maximum(qa - self._hi, self._lo - qa).max(axis=0)

    def recorder(self, n: int) -> PredictionRecorder:
        """A fresh observer of a rollout of n integration steps (resets the cost)."""
        return PredictionRecorder(self.law, self.cost, n)

    def predict(self, q0: np.ndarray, pattern: StepPattern) -> Prediction:
        """The step of `pattern` integrated from q0 (nq,): cost, verdict and what it saw."""
        t0 = time.perf_counter()
        n = time_grid_size(pattern, self.config.dt_s)
        rec = self.recorder(n)
        run = rollout(self.law, q0, pattern, self.config.dt_s, observer=rec, reset=True)
        return self.result(run, rec, time.perf_counter() - t0)

    def verdict(self, run: Rollout, rec: PredictionRecorder) -> str:
        """The first reason, in time, why the rollout is infeasible ("feasible": none).

        At one step the checks go joint limits (of q_{i+1}), collision, self-collision, task
        error; a singular system overrides them all. The law clamps joints at their margined
        ranges, so a joint limit mostly shows as a task error at a step where a joint is
        clamped: that is reported as "joint_limit" (the tasks cannot be met inside the
        limits).
        """
        if run.singular_at is not None:
            return "singularity"
        qa = run.q[1:, self._active_joint_q]
        bad = np.stack(
            [
                np.any((qa < self._lo) | (qa > self._hi), axis=1),
                rec.env < 0.0,
                rec.slf < 0.0,
                np.abs(run.task_error[:, POSITION_ROWS]).max(axis=1) > self.config.max_task_error_m,
            ]
        )  # (4, n)
        steps = np.flatnonzero(bad.any(axis=0))
        if not steps.size:
            return "feasible"
        first = bad[:, steps[0]]
        if not first[:3].any() and rec.clamped[steps[0]].any():
            return "joint_limit"
        return REASONS[1 + int(np.argmax(first))]

    def result(self, run: Rollout, rec: PredictionRecorder, wall_time_s: float) -> Prediction:
        """The `Prediction` of a rollout observed by `rec` (which it finishes)."""
        rec.finish(run)
        reason = self.verdict(run, rec)
        return Prediction(
            t_s=run.t_s,
            q=run.q,
            cost=rec.cost.value(),
            feasible=reason == "feasible",
            reason=reason,
            min_env_distance_m=rec.env,
            min_self_distance_m=rec.slf,
            com_m=rec.com,
            soles_m=rec.soles,
            wall_time_s=wall_time_s,
            cost_terms=rec.cost.terms(),
            clamped_steps={
                JOINT_NAMES[j - 6]: np.flatnonzero(rec.clamped[:, j]).tolist()
                for j in np.flatnonzero(rec.clamped.any(axis=0))
            },
        )


#: Position rows of the task (CoM, left sole, right sole): the task-error check reads them.
POSITION_ROWS = np.r_[0:3, 6:9, 12:15]


def time_grid_size(pattern: StepPattern, dt_s: float) -> int:
    """n, the number of integration steps of `pattern`'s step at dt_s [s]."""
    return time_grid(pattern.t_start_s, pattern.t_end_s, dt_s).size - 1
