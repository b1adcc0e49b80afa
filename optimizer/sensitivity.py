"""Analytical gradient of the predicted cost: forward sensitivities, paper eq. (15).

The prediction (`optimizer/prediction.py`) integrates x_{i+1} = x_i (+) dt_i f(x_i, w_d,i(p),
wd_d,i(p)) with forward Euler (`optimizer/rollout.py`) and sums the cost of eq. (3) over the
steps (`optimizer/cost.py`). Differentiating the discrete recursion (eq. 14) gives the
recursion of the sensitivities X_i = dx_i/dp (eq. 15):

    X_{i+1} = d(x (+) dt f)/dx X_i + dt df/dw_d dw_d,i/dp + dt df/dwd_d dwd_d,i/dp,   X_0 = 0

and dH_opt/dp = sum_i dt_i dh_i/dx X_i + dh_i/dv dv_i/dp alongside. The pass observes the
prediction's own rollout (the same law, the same steps, the same cost code: value trajectory
and cost are the prediction's to the last bit) and propagates the m = n_opt columns of X next
to it: df/dx of one call in `optimizer/velocity_tangent.py` (with the collision pairs'
witness-point motion in `optimizer/witness.py`), dw_d/dp in
`optimizer/reference_sensitivity.py`, and here the step q <- q (+) v dt differentiated with
`pin.dIntegrate` (ARG0 for q, ARG1 for the increment) and offset <- offset + dt offset_rate.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from optimizer.prediction import Prediction, PredictionRecorder, Predictor, time_grid_size
from optimizer.reference_sensitivity import (
    ReferenceSensitivity,
    movement_jacobian,
    reference_sensitivity,
)
from optimizer.rollout import rollout, time_grid
from optimizer.velocity_tangent import CallState, VelocityTangent
from planner.walking_pattern import StepParams, StepPattern
from robot.control_law import TaskReference

__all__ = [
    "ForwardSensitivity",
    "ReferenceSensitivity",
    "SensitivityResult",
    "cost_gradient",
    "movement_jacobian",
    "reference_sensitivity",
]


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
        prediction: The pass's prediction (cost, verdict), equal to `Predictor.predict`'s.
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
    prediction: Prediction | None = None


class _Tangents:
    """The sensitivities' side of the prediction's rollout (a `RolloutObserver`)."""

    def __init__(self, sens: ForwardSensitivity, rec: PredictionRecorder, d_ref, n: int):
        self.tangent, self.rec, self.d_ref = sens.tangent, rec, d_ref
        self.law, self.model = sens.law, sens.law.model
        nv, m = self.model.nv, d_ref.d_pos.shape[2]
        self.Q = np.zeros((n + 1, nv, m))  # tangent-space dq_i/dp
        self.off = np.zeros((6, m))  # d offset / dp
        self.rate = np.zeros((6, m))  # d offset_rate (previous call) / dp
        self.v_prev = np.zeros((nv, m))  # d v_prev / dp
        self.n_active = np.zeros(n, int)
        self.active_pairs: list[tuple] = []
        self.state: CallState | None = None
        rec.cost.reset(m)

    def before(self, i: int, q: np.ndarray, ref: TaskReference) -> None:
        self.state = self.tangent.capture(ref)

    def after(self, i: int, q: np.ndarray, ref: TaskReference, v: np.ndarray, dt_s: float) -> None:
        self.rec.after(i, q, ref, v, dt_s)
        law, state, Q = self.law, self.state, self.Q
        self.tangent.distances(ref, state)
        if state.reset:
            self.off[:] = 0.0
        dv, d_rate = self.tangent(
            q, ref, state, Q[i], self.off, self.rate, self.v_prev,
            self.d_ref.d_pos[i], self.d_ref.d_vel[i],
        )  # fmt: skip
        pairs = state.pairs
        d_a = law.config.activation_distance_m
        d_h = np.zeros(dv.shape[1])
        for pair in pairs:
            d_h += (-2.0 * (d_a - pair.distance_m) / d_a**2) * (pair.J_d @ Q[i])
        self.rec.cost.add_gradient(dt_s, v, dv, q, Q[i], d_h)
        self.n_active[i] = len(pairs)
        self.active_pairs.append(tuple(sorted(pair.index for pair in pairs)))
        # the tangent of ControlLaw.advance: offset and configuration
        if ref.swing >= 0:
            self.off = self.off + dt_s * d_rate
        else:
            self.off = np.zeros_like(self.off)
        if law.collision is not None:
            self.rate = d_rate
        self.v_prev = dv
        step = v * dt_s
        Jq = pin.dIntegrate(self.model, q, step, pin.ARG0)
        Jv = pin.dIntegrate(self.model, q, step, pin.ARG1)
        Q[i + 1] = Jq @ Q[i] + dt_s * (Jv @ dv)


class ForwardSensitivity:
    """Eq. (15) next to the prediction of `predictor` (same law instance, own derivative data).

    The law is the predictor's: a pass observes the very rollout `Predictor.predict` runs.
    """

    def __init__(self, predictor: Predictor):
        self.predictor = predictor
        self.law = predictor.law
        self.model = self.law.model
        self.tangent = VelocityTangent(self.law)

    def run(self, q0: np.ndarray, pattern: StepPattern, d_ref: ReferenceSensitivity):
        """The prediction of `pattern` from q0 with dH_opt/dp (see :class:`SensitivityResult`)."""
        t_wall = time.perf_counter()
        pr = self.predictor
        n = time_grid_size(pattern, pr.config.dt_s)
        rec = pr.recorder(n)
        obs = _Tangents(self, rec, d_ref, n)
        self.tangent.degenerate = self.tangent.approximate = 0
        run = rollout(self.law, q0, pattern, pr.config.dt_s, observer=obs, reset=True)
        if run.singular_at is not None:
            obs.Q[run.singular_at + 1 :] = obs.Q[run.singular_at]
        wall = time.perf_counter() - t_wall
        prediction = pr.result(run, rec, wall)  # adds the cost's terms
        return SensitivityResult(
            cost=rec.cost.value(),
            grad=rec.cost.gradient(),
            q=run.q,
            dq_dp=obs.Q,
            n_active=obs.n_active,
            active_pairs=obs.active_pairs,
            degenerate_pairs=self.tangent.degenerate,
            approximate_pairs=self.tangent.approximate,
            singular=run.singular_at is not None,
            wall_time_s=wall,
            prediction=prediction,
        )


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
