"""Budgets of the anytime optimiser: wall time in normal runs, integration counts in tests.

The optimiser asks `allows(n)` before it starts work that costs n integrations of the
step (a gradient, a line-search evaluation) and `charge(n, seconds)` after it. A wall-clock
budget answers from a conservative estimate of one integration's cost: :data:`COST_MARGIN`
times the largest cost measured in this step, or before the step's first integration the
estimate of the episode's :class:`CostRecord` (the same over the last :data:`COST_WINDOW`
integrations of earlier steps). So it does not start work that would not fit even when a
call is slower than the ones before (single predictions vary by up to 30 % on a loaded
2-core machine); ``reserve_s`` keeps room for what the step's planning does after the last
integration. (The step's own costs, not the episode's: a step-over's predictions cost
several times a flat step's, and would starve the steps after it.) Its clock is injected
(tests pass a fake or a slowed clock). A count budget (`--deterministic`) only counts, so a
run gives the same result on any machine.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

from optimizer.exceptions import OptimizerError

#: The margin on the largest recent cost [-]: work is planned with this many times the
#: slowest of the last :data:`COST_WINDOW` calls (single calls vary by up to 30 %).
COST_MARGIN = 1.3
#: How many recent costs a :class:`CostRecord` keeps.
COST_WINDOW = 30


class CostRecord:
    """Recent wall times of one kind of work (an integration of the step, a pattern, the
    end of a step's planning); :meth:`estimate_s` is the conservative cost of the next one."""

    def __init__(self, window: int = COST_WINDOW, margin: float = COST_MARGIN) -> None:
        if window < 1 or not margin >= 1.0:
            raise OptimizerError(f"CostRecord needs window >= 1 and margin >= 1, got "
                                 f"{window}, {margin}")  # fmt: skip
        self.margin = margin
        self._seconds: deque[float] = deque(maxlen=window)
        self._largest_s = 0.0

    def add(self, seconds: float) -> None:
        self._seconds.append(float(seconds))
        self._largest_s = max(self._largest_s, float(seconds))

    def estimate_s(self) -> float:
        """``margin`` x the largest recent cost [s]; 0 before the first."""
        return self.margin * max(self._seconds) if self._seconds else 0.0

    def worst_s(self) -> float:
        """``margin`` x the largest cost ever added [s] (what must be reserved for work that
        cannot be skipped: a step-over's prediction costs several times a flat step's, and
        the recent window may hold only flat ones); 0 before the first."""
        return self.margin * self._largest_s


class WallClockBudget:
    """At most `seconds` of wall time from `start` (default: construction), read from
    `clock`.

    Args:
        seconds: The budget [s], > 0.
        clock: The clock [s].
        start: When the budget began, on `clock` (e.g. when the step's planning began, so
            that the search and pattern already count); None: now.
        costs: The record of one integration's cost, shared by the steps of an episode; None:
            a new one.
        reserve_s: Time kept free at the end for the work after the last integration [s].
    """

    def __init__(
        self,
        seconds: float,
        clock: Callable[[], float] = time.perf_counter,
        *,
        start: float | None = None,
        costs: CostRecord | None = None,
        reserve_s: float = 0.0,
    ):
        if not seconds > 0:
            raise OptimizerError(f"budget must be > 0 s, got {seconds}")
        self.seconds = seconds
        self.clock = clock
        self.start = clock() if start is None else start
        self.costs = CostRecord() if costs is None else costs
        self.reserve_s = reserve_s
        self.integrations = 0
        self._largest_s = 0.0  # the largest cost of one integration in this step

    def elapsed(self) -> float:
        return self.clock() - self.start

    def integration_cost_s(self) -> float:
        """The conservative cost of one integration [s] (module docstring)."""
        if self.integrations == 0:
            return self.costs.estimate_s()
        return self.costs.margin * self._largest_s

    def remaining_s(self) -> float:
        """What is left of the budget after the reserve [s] (negative when overdrawn)."""
        return self.seconds - self.reserve_s - self.elapsed()

    def allows(self, n_integrations: int) -> bool:
        return n_integrations * self.integration_cost_s() <= self.remaining_s()

    def charge(self, n_integrations: int, seconds: float) -> None:
        self.integrations += n_integrations
        if n_integrations > 0:
            per = seconds / n_integrations
            self._largest_s = max(self._largest_s, per)
            self.costs.add(per)

    def allows_extra(self, seconds: float, n_integrations: int) -> bool:
        """Whether `seconds` of other work (a search) and then `n_integrations` still fit."""
        return seconds + n_integrations * self.integration_cost_s() <= self.remaining_s()


class CountBudget:
    """At most `max_integrations` integrations of the step (deterministic). Its `clock`
    only times the work for the record; nothing it decides depends on it."""

    def __init__(self, max_integrations: int):
        if max_integrations < 1:
            raise OptimizerError(f"max_integrations must be >= 1, got {max_integrations}")
        self.max_integrations = max_integrations
        self.integrations = 0
        self.clock = time.perf_counter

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
