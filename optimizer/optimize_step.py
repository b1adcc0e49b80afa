"""Evaluation, re-initialisation and optimisation of one step's parameters (Sec. III).

    1. predict the heuristic set p_ref (the planner's) -> cost_ref, feasible_ref;
    2. re-initialisation, eq. (2): while the set is infeasible, adapt it (raise the swing:
       dz, then dy, as the paper does for its step 8) and predict again; if no adapted
       set is feasible, report it (the caller asks the planner again without that step);
    3. gradient descent, eq. (4), with Armijo backtracking, eqs. (5)-(6), within the
       bounds, from the (checked) initial set; convergence stop on a small relative
       improvement or step; anytime: a budget (wall clock or integration count) stops it
       and the best feasible set found so far is returned, never one costlier than the
       initial set.
Gradients: forward finite differences, or a provider of `optimizer/gradient.py` (the
analytic sensitivities of eq. 15 with `--gradient analytic`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from optimizer.gradient import fd_gradient
from optimizer.line_search import ArmijoConfig, armijo, scaled_direction
from optimizer.prediction import Prediction


@dataclass(frozen=True)
class OptimizerConfig:
    """Settings of the descent.

    Attributes:
        max_iterations: Upper bound on gradient iterations.
        rel_tol: Stop when an iteration improves the cost by less than this fraction.
        step_tol: Stop when the accepted step is shorter than this (parameter units).
        fd_step: Forward-difference step of the gradient (parameter units, m).
        first_step_fraction: The first line search tries a step this fraction of the
            bounds' diagonal long in the box's unit coordinates (gradients have the cost's
            arbitrary scale); the direction is the box-scaled projected gradient
            (`optimizer.line_search.scaled_direction`), so every free parameter moves.
        reinit_dz_m: Increments of dz tried by the re-initialisation [m].
        reinit_dy_m: Increments of dy tried after that [m].
        reinit_step_over_pitch_rad: Swing pitch changes of the step-over grid [rad].
        reinit_toe_off_rad: Toe-off change of the step-over grid [rad].
        reinit_reserve: Predictions of the step that the re-initialisation leaves in the
            budget: eq. (2)'s last resort, the planner's alternative
            (`optimizer.replan`), needs two (a 39-set step-over grid used a whole count
            budget of 40, and the alternative was never asked for).
        armijo: Line-search constants c and rho.
    """

    max_iterations: int = 20
    rel_tol: float = 1e-3
    step_tol: float = 1e-5
    fd_step: float = 1e-4
    first_step_fraction: float = 0.2
    reinit_dz_m: tuple[float, ...] = (0.02, 0.04, 0.06, 0.09, 0.12)
    reinit_dy_m: tuple[float, ...] = (0.02, 0.04, 0.06)
    reinit_step_over_pitch_rad: tuple[float, ...] = (
        math.radians(10.0),
        -math.radians(10.0),
        math.radians(20.0),
        -math.radians(20.0),
    )
    reinit_toe_off_rad: float = math.radians(15.0)
    reinit_reserve: int = 2
    armijo: ArmijoConfig = field(default_factory=ArmijoConfig)


@dataclass
class StepOptimization:
    """What the optimiser did for one step."""

    p_ref: np.ndarray
    p_opt: np.ndarray
    cost_ref: float
    cost_opt: float
    feasible_ref: bool
    reason_ref: str
    feasible_opt: bool
    reason_opt: str
    iterations: int
    accepted_steps: int
    reinit: int
    integrations: int
    cost_history: list[float]
    prediction_ref: Prediction
    prediction_opt: Prediction
    integration_times_s: list[float]

    @property
    def predict_time_s(self) -> float:
        return float(np.median(self.integration_times_s)) if self.integration_times_s else 0.0


def reinit_candidates(
    p: np.ndarray, labels: tuple[str, ...], config: OptimizerConfig, reason: str = ""
):
    """Adapted sets of eq. (2): the swing raised (dz), then moved (dy) on top of it (the
    paper's order). A set with a swing pitch and a toe-off (a step over an obstacle,
    `FootPitchExtension`) is adapted on a small grid instead, nearest sets first: dz raised
    or not, dy kept, zero or moved forward, pitch and toe-off changed, because there the
    trailing leg's joint limits, not only the clearance, decide (`reason` picks the order:
    a collision tries the raised swings first)."""
    vertical = [i for i, name in enumerate(labels) if name in ("dz", "v1", "v2", "v3")]
    sagittal = [i for i, name in enumerate(labels) if name in ("dy", "s1", "s2", "s3")]
    if "pitch" in labels:
        yield from _step_over_candidates(p, labels, vertical, sagittal, config, reason)
        return
    for dz in config.reinit_dz_m:
        cand = p.copy()
        cand[vertical] += dz
        yield cand
    for dy in config.reinit_dy_m:
        for sign in (1.0, -1.0):
            cand = p.copy()
            cand[vertical] += config.reinit_dz_m[-1]
            cand[sagittal] += sign * dy
            yield cand


def _step_over_candidates(p, labels, vertical, sagittal, config, reason):
    """The grid of :func:`reinit_candidates` for sets with pitch and toe-off, nearest
    first in units of each axis' step (a raised swing first on a collision)."""
    pitch, toe = labels.index("pitch"), labels.index("toe_off")
    dy_mid = float(np.mean(p[sagittal])) if sagittal else 0.0
    cands = []
    for i, dz in enumerate((0.0, *config.reinit_dz_m[1:3])):
        for j, dy in enumerate((0.0, -dy_mid, config.reinit_dy_m[-1] - dy_mid)):
            for k, d_pitch in enumerate((0.0, *config.reinit_step_over_pitch_rad)):
                for m, d_toe in enumerate((0.0, config.reinit_toe_off_rad)):
                    if i == j == k == m == 0:
                        continue
                    cand = p.copy()
                    cand[vertical] += dz
                    if sagittal:
                        cand[sagittal] += dy
                    cand[pitch] += d_pitch
                    cand[toe] += d_toe
                    # distance in grid steps; a collision tries the raised swings first
                    dist = (0.5 if reason == "collision" else 1.0) * i + j + (k + 1) // 2 + m
                    cands.append((dist, len(cands), cand))
    for _, _, cand in sorted(cands, key=lambda c: (c[0], c[1])):
        yield cand


class _Evaluations:
    """Predictions charged to the budget, their wall times and the cost history."""

    def __init__(self, predict: Callable[[np.ndarray], Prediction], budget):
        self.predict = predict
        self.budget = budget
        self.times: list[float] = []
        self.history: list[float] = []

    def run(self, p: np.ndarray) -> Prediction:
        # charged with the budget's clock over the whole call (the pattern of the set too)
        clock = self.budget.clock
        t0 = clock()
        pred = self.predict(p)
        self.times.append(pred.wall_time_s)
        self.budget.charge(1, clock() - t0)
        return pred

    def trial(self, p: np.ndarray):
        """A line search's evaluation: (cost, prediction), None when the budget is spent; an
        infeasible set is never accepted: it counts as infinitely costly."""
        if not self.budget.allows(1):
            return None
        out = self.run(p)
        return (out.cost if out.feasible else np.inf), out


def reinitialise_set(ev: _Evaluations, p_ref, pred_ref, lo, hi, labels, config):
    """Eq. (2): the first feasible adapted set, (p, prediction, sets tried); the reference
    itself when none is (or the budget, less ``config.reinit_reserve`` predictions, ends
    first)."""
    reinit = 0
    for cand in reinit_candidates(p_ref, labels, config, pred_ref.reason):
        cand = np.clip(cand, lo, hi)
        if not ev.budget.allows(1 + config.reinit_reserve):
            break
        reinit += 1
        trial = ev.run(cand)
        if trial.feasible:
            return cand, trial, reinit
    return p_ref, pred_ref, reinit


def _gradient(ev: _Evaluations, p, pred, lo, hi, config, gradient, gradient_cost):
    """dH/dp at p: forward differences through the evaluations, or the provider's."""
    if gradient is None:
        return fd_gradient(lambda x: ev.run(x).cost, p, lo, hi, config.fd_step, pred.cost)
    clock = ev.budget.clock
    t0 = clock()
    est = gradient(p, pred.cost, lo, hi)
    ev.times.extend(est.integration_times_s)
    ev.budget.charge(gradient_cost if gradient_cost is not None else est.integrations,
                     clock() - t0)  # fmt: skip
    return est.grad


def descend_from(ev: _Evaluations, p, pred, lo, hi, config, gradient=None, gradient_cost=None):
    """Eqs. (4)-(6) from the feasible set p: (best set, its prediction, iterations, accepted
    steps); the cost history grows in `ev.history`."""
    best_p, best = p, pred
    iterations = accepted = 0
    h_next = None  # first line search: a step of `first_step_fraction` of the box
    cost_n = p.size if gradient_cost is None else gradient_cost
    for _ in range(config.max_iterations):
        if not ev.budget.allows(cost_n + 1):  # a gradient and at least one line search step
            break
        grad = _gradient(ev, p, pred, lo, hi, config, gradient, gradient_cost)
        iterations += 1
        direction = scaled_direction(grad, p, lo, hi)
        if h_next is None:
            # first step: first_step_fraction of the unit box's diagonal, in unit coordinates
            u_norm = float(np.linalg.norm(direction / np.maximum(hi - lo, 1e-12)))
            h_next = (
                config.first_step_fraction * math.sqrt(p.size) / u_norm if u_norm > 0 else 0.0
            )
        ls = armijo(
            ev.trial, p, pred.cost, grad, lo, hi, config.armijo, h0=h_next, direction=direction
        )
        if not ls.accepted:
            ev.history.append(pred.cost)
            break
        accepted += 1
        improvement = (pred.cost - ls.cost) / max(abs(pred.cost), 1e-12)
        step_len = float(np.linalg.norm(ls.p - p))
        p, pred = ls.p, ls.payload
        ev.history.append(pred.cost)
        # next line search starts a little larger than the accepted step
        h_next = ls.step_size / config.armijo.rho
        if pred.cost < best.cost:
            best_p, best = p, pred
        if improvement < config.rel_tol or step_len < config.step_tol:
            break
    return best_p, best, iterations, accepted


def optimize(
    predict: Callable[[np.ndarray], Prediction],
    p0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    labels: tuple[str, ...],
    budget,
    config: OptimizerConfig = OptimizerConfig(),
    *,
    descend: bool = True,
    reinitialise: bool = True,
    gradient=None,
    gradient_cost: int | None = None,
) -> StepOptimization:
    """Evaluate, repair and improve p0; see the module docstring.

    `gradient`: a `GradientProvider` (`optimizer/gradient.py`); None: forward differences
    through `predict`. `gradient_cost`: what one gradient costs in integrations of the step,
    for the budget's look-ahead and its charge (default: n for differences, the provider's
    count otherwise; the loop passes `ANALYTIC_GRADIENT_COST` for the analytic pass).
    """
    ev = _Evaluations(predict, budget)
    p_ref = np.clip(np.asarray(p0, float), lo, hi)
    pred_ref = ev.run(p_ref)
    p, pred, reinit = p_ref, pred_ref, 0
    if not pred.feasible and reinitialise:
        p, pred, reinit = reinitialise_set(ev, p_ref, pred_ref, lo, hi, labels, config)
    best_p, best = p, pred
    ev.history.append(pred.cost)
    iterations = accepted = 0
    if descend and pred.feasible:
        best_p, best, iterations, accepted = descend_from(
            ev, p, pred, lo, hi, config, gradient, gradient_cost
        )
    return StepOptimization(
        p_ref=p_ref,
        p_opt=best_p,
        cost_ref=pred_ref.cost,
        cost_opt=best.cost,
        feasible_ref=pred_ref.feasible,
        reason_ref=pred_ref.reason,
        feasible_opt=best.feasible,
        reason_opt=best.reason,
        iterations=iterations,
        accepted_steps=accepted,
        reinit=reinit,
        integrations=budget.integrations,
        cost_history=ev.history,
        prediction_ref=pred_ref,
        prediction_opt=best,
        integration_times_s=ev.times,
    )
