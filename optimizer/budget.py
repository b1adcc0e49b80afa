"""Budgets of the anytime optimiser: wall time in normal runs, integration counts in tests.

The optimiser asks `allows(n)` before it starts work that costs n integrations of the
step (a gradient, a line-search evaluation) and `charge(n, seconds)` after it. A wall-clock
budget answers from the measured median cost of one integration, so it never starts work
that will not fit; its clock is injected (tests pass a fake clock). A count budget
(`--deterministic`) only counts, so a run gives the same result on any machine.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from optimizer.exceptions import OptimizerError


class WallClockBudget:
    """At most `seconds` of wall time from construction, read from `clock`."""

    def __init__(self, seconds: float, clock: Callable[[], float] = time.perf_counter):
        if not seconds > 0:
            raise OptimizerError(f"budget must be > 0 s, got {seconds}")
        self.seconds = seconds
        self.clock = clock
        self.start = clock()
        self._costs: list[float] = []  # wall time of single integrations [s]
        self.integrations = 0

    def elapsed(self) -> float:
        return self.clock() - self.start

    def integration_cost_s(self) -> float:
        return float(np.median(self._costs)) if self._costs else 0.0

    def allows(self, n_integrations: int) -> bool:
        return self.elapsed() + n_integrations * self.integration_cost_s() <= self.seconds

    def charge(self, n_integrations: int, seconds: float) -> None:
        self.integrations += n_integrations
        if n_integrations > 0:
            self._costs.append(seconds / n_integrations)

    def allows_extra(self, seconds: float, n_integrations: int) -> bool:
        """Whether `seconds` of other work (a search) and then `n_integrations` still fit."""
        return self.elapsed() + seconds + n_integrations * self.integration_cost_s() <= self.seconds


class CountBudget:
    """At most `max_integrations` integrations of the step (deterministic)."""

    def __init__(self, max_integrations: int):
        if max_integrations < 1:
            raise OptimizerError(f"max_integrations must be >= 1, got {max_integrations}")
        self.max_integrations = max_integrations
        self.integrations = 0

    def allows(self, n_integrations: int) -> bool:
        return self.integrations + n_integrations <= self.max_integrations

    def charge(self, n_integrations: int, seconds: float) -> None:
        del seconds
        self.integrations += n_integrations

    def allows_extra(self, seconds: float, n_integrations: int) -> bool:
        """Other work (a search) is bounded by its own count in deterministic mode; only
        the integrations are counted here."""
        del seconds
        return self.allows(n_integrations)
