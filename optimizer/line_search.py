"""Armijo backtracking, the paper's eqs. (5)-(6).

From p, along the negative gradient g, the step size h is shrunk by rho until
    H(p - h g) <= H(p) - c ||g||^2 h                                              (5)
holds (h <- rho h, eq. 6). Steps are projected onto the bounds; the Armijo test then uses
the projected step's actual length (the projected-gradient form of the condition). A
descent direction other than g (the optimiser's box-scaled projected gradient, see
:func:`scaled_direction`) may be given; the test is then H(trial) <= H(p) - c g.(p - trial).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from optimizer.exceptions import OptimizerError


@dataclass(frozen=True)
class ArmijoConfig:
    c: float = 1e-4  # sufficient-decrease constant, in (0, 1)
    rho: float = 0.5  # shrink factor, in (0, 1)
    h0: float = 1.0  # first step size (the optimiser scales it to the bounds)
    max_backtracks: int = 30

    def __post_init__(self) -> None:
        if not 0.0 < self.c < 1.0:
            raise OptimizerError(f"Armijo c must be in (0, 1), got {self.c}")
        if not 0.0 < self.rho < 1.0:
            raise OptimizerError(f"Armijo rho must be in (0, 1), got {self.rho}")


@dataclass
class LineSearchResult:
    accepted: bool
    p: np.ndarray
    cost: float
    step_size: float
    evaluations: int
    payload: object = None  # whatever the evaluation returned beside the cost


def armijo(
    evaluate: Callable[[np.ndarray], tuple[float, object] | None],
    p: np.ndarray,
    cost: float,
    grad: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    config: ArmijoConfig,
    h0: float | None = None,
    direction: np.ndarray | None = None,
) -> LineSearchResult:
    """Backtrack from step h0 along -direction (default -grad); `evaluate` returns (cost,
    payload) or None when the budget does not allow another evaluation (the search then
    stops, not accepted)."""
    h = config.h0 if h0 is None else h0
    d = grad if direction is None else direction
    evaluations = 0
    for _ in range(config.max_backtracks + 1):
        trial = np.clip(p - h * d, lo, hi)
        step = p - trial
        if not np.any(step):
            break
        out = evaluate(trial)
        if out is None:
            break
        evaluations += 1
        trial_cost, payload = out
        # projected Armijo: the decrease must beat c * grad . (p - trial)
        if trial_cost <= cost - config.c * float(grad @ step):
            return LineSearchResult(True, trial, trial_cost, h, evaluations, payload)
        h *= config.rho
    return LineSearchResult(False, p, cost, h, evaluations)


def scaled_direction(
    grad: np.ndarray, p: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """The box-scaled projected gradient D P g (the direction of -step), D = diag((hi -
    lo)^2), P zeroing the components that point out of the box at a bound (p at lo with
    g > 0, p at hi with g < 0).

    A plain gradient step moves the parameters in proportion to their derivatives, whose
    units differ (dz, dy in m, H in m but with a much smaller range, a pitch in rad), and
    a component pushing into its bound takes the whole first step while it is clipped away:
    then the others barely move. In the box's unit coordinates u = (p - lo) / (hi - lo) the
    step is the steepest descent, and every free parameter with a gradient moves.
    """
    span = np.asarray(hi, float) - np.asarray(lo, float)
    g = np.asarray(grad, float).copy()
    blocked = ((p <= lo) & (g > 0.0)) | ((p >= hi) & (g < 0.0))
    g[blocked] = 0.0
    return span * span * g
