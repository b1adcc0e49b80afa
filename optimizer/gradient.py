"""Gradients of the predicted cost H_opt(p) for the descent (paper Sec. III-F).

Two providers with one signature, so that the optimiser can take `--gradient fd|analytic`:

    provider(p, cost_p, lo, hi) -> GradientEstimate

- `FiniteDifferenceGradient`: forward differences, one prediction per parameter (n_opt
  integrations); a step that would leave the box goes backwards instead.
- `AnalyticGradient`: the forward-sensitivity recursion of eq. (15)
  (`optimizer/sensitivity.py`): one prediction with the sensitivities alongside (the CoM rows
  of the pattern by finite differences of the pattern generator, as the paper does).

Each estimate says how many integrations it ran and how long it took, for the budget.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from optimizer.exceptions import OptimizerError
from optimizer.sensitivity import ForwardSensitivity, cost_gradient

#: What the loop charges one analytic gradient (eq. 15, `AnalyticGradient`) in integrations
#: of the step, per parameterisation, for the budget's look-ahead and the deterministic
#: count: T_grad / T_int of the analytic gradient as the loop builds it, rounded up with
#: room for the spread. `lola bench` prints both (`t_grad_over_t_int.analytic_n3`,
#: `.analytic_n7`) beside these charges. Measured on paper_simulation's stepping-over step
#: (`lola bench --repeats 20`, 2 cores, Python 3.11, session 13): n3 8.2 T_int -> 9; n7 9.9
#: T_int -> 11 (the compiled control law made T_int 2.2 times faster, the sensitivities'
#: own numpy work not: session 12 measured 5.5 and 6.4 against charges of 4 and 5, the
#: session before 3.2 and 4.0); forward differences cost n + 1 integrations (5.0 and 9.2
#: T_int measured beside them).
ANALYTIC_GRADIENT_COST: dict[str, int] = {"n3": 9, "n7": 11}


@dataclass
class GradientEstimate:
    """dH_opt/dp at p and what it cost.

    Attributes:
        grad: The gradient (m,).
        integrations: Predictions (integrations of a step) run for it.
        wall_time_s: Wall time [s].
        integration_times_s: Wall time of each integration [s] (empty when not separable).
    """

    grad: np.ndarray
    integrations: int
    wall_time_s: float
    integration_times_s: list[float]


class GradientProvider(Protocol):
    """dH_opt/dp at p, given the cost at p and the box [lo, hi]."""

    name: str

    def __call__(
        self, p: np.ndarray, cost_p: float, lo: np.ndarray, hi: np.ndarray
    ) -> GradientEstimate: ...


def fd_gradient(
    cost_fn: Callable[[np.ndarray], float],
    p: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    step: float,
    cost_p: float | None = None,
) -> np.ndarray:
    """Forward differences (cost_fn(p + h e_j) - cost_fn(p)) / h, h = -step at the upper bound.

    Args:
        cost_fn: p -> H_opt(p).
        p: Parameter set (m,).
        lo, hi: Bounds (m,); p + h e_j is clipped into them.
        step: Difference step (parameter units), > 0.
        cost_p: cost_fn(p) if known (saves one evaluation).
    """
    if not step > 0:
        raise OptimizerError(f"step must be > 0, got {step}")
    p = np.asarray(p, float)
    f0 = cost_fn(p) if cost_p is None else cost_p
    grad = np.empty(p.size)
    for j in range(p.size):
        h = step if p[j] + step <= hi[j] else -step
        e = np.zeros(p.size)
        e[j] = h
        grad[j] = (cost_fn(np.clip(p + e, lo, hi)) - f0) / h
    return grad


@dataclass
class FiniteDifferenceGradient:
    """Forward differences through `predict(p)` (a `Prediction` with `cost`, `wall_time_s`)."""

    predict: Callable
    step: float = 1e-4
    name: str = "fd"

    def __call__(self, p, cost_p, lo, hi) -> GradientEstimate:
        t0 = time.perf_counter()
        times: list[float] = []

        def cost(x: np.ndarray) -> float:
            pred = self.predict(x)
            times.append(pred.wall_time_s)
            return pred.cost

        grad = fd_gradient(cost, p, lo, hi, self.step, cost_p)
        return GradientEstimate(grad, len(times), time.perf_counter() - t0, times)


@dataclass
class AnalyticGradient:
    """Eq. (15) through `sensitivity.cost_gradient`.

    Attributes:
        sensitivity: `ForwardSensitivity` on the predictor of the optimisation.
        q0: The prediction's initial configuration (nq,).
        pattern_of: p -> the step's pattern.
        apply: p -> the step's StepParams (the parameterisation).
        fd_step: Finite-difference step of the pattern's CoM rows.
    """

    sensitivity: ForwardSensitivity
    q0: np.ndarray
    pattern_of: Callable
    apply: Callable
    fd_step: float = 1e-4
    name: str = "analytic"

    def __call__(self, p, cost_p, lo, hi) -> GradientEstimate:
        del cost_p, lo, hi  # the pass recomputes the cost; no step leaves the box
        res = cost_gradient(
            self.sensitivity, self.q0, self.pattern_of, self.apply, p, fd_step=self.fd_step
        )
        # one pass, not separable into integrations: no time for the integrations' median
        return GradientEstimate(res.grad, 1, res.wall_time_s, [])


@dataclass
class MixedGradient:
    """Eq. (15) for the first `n_analytic` components and forward differences through
    `predict` for the rest (the swing pitch and the toe-off of `FootPitchExtension`, whose
    reference sensitivities the pass does not model): the analytic pass sees the base set
    only, with the rest held at the iterate's values.

    Attributes:
        sensitivity, q0: As for `AnalyticGradient`.
        pattern_of, apply: p -> the step's pattern / StepParams, for the whole p.
        predict: p -> the step's `Prediction`, for the whole p.
        n_analytic: How many leading components the analytic pass differentiates.
        step: Forward-difference step of the rest.
    """

    sensitivity: ForwardSensitivity
    q0: np.ndarray
    pattern_of: Callable
    apply: Callable
    predict: Callable
    n_analytic: int
    step: float = 1e-4
    name: str = "analytic"

    def __call__(self, p, cost_p, lo, hi) -> GradientEstimate:
        t0 = time.perf_counter()
        p = np.asarray(p, float)
        k = self.n_analytic
        rest_p = p[k:].copy()

        def whole(base: np.ndarray) -> np.ndarray:
            return np.concatenate([base, rest_p])

        analytic = AnalyticGradient(
            self.sensitivity,
            self.q0,
            lambda base: self.pattern_of(whole(base)),
            lambda base: self.apply(whole(base)),
        )(p[:k], cost_p, lo[:k], hi[:k])
        times: list[float] = []

        def cost(x: np.ndarray) -> float:
            pred = self.predict(np.concatenate([p[:k], x]))
            times.append(pred.wall_time_s)
            return pred.cost

        rest = fd_gradient(cost, rest_p, lo[k:], hi[k:], self.step, cost_p)
        wall = time.perf_counter() - t0
        return GradientEstimate(
            np.concatenate([analytic.grad, rest]), analytic.integrations + len(times), wall, times
        )


GRADIENTS = ("fd", "analytic")
