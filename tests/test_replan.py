"""Replanning inside the step's one budget (optimizer/replan.py), with an injected clock."""

from types import SimpleNamespace

import numpy as np

from optimizer.budget import CountBudget, WallClockBudget
from optimizer.replan import optimise_with_replans


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def make_step(rng, clock, budget, feasible_at=None):
    """An optimiser that spends a random number of integrations (each advancing the clock
    by `wall`, charged to `budget` as the real one does) and a planner whose searches take
    up to `search_s`; the alternative number `feasible_at` (1-based) is feasible."""
    wall = rng.uniform(0.005, 0.05)
    search_s = rng.uniform(0.0, 0.3)
    asked = []

    def optimise(plan):
        n = 1  # the reference prediction always runs
        clock.t += wall
        budget.charge(1, wall)
        while budget.allows(1) and n < rng.integers(1, 30):
            clock.t += wall
            budget.charge(1, wall)
            n += 1
        return SimpleNamespace(result=SimpleNamespace(feasible_opt=plan == feasible_at))

    def replan(last):
        asked.append(last)
        clock.t += rng.uniform(0.0, search_s)
        return len(asked)

    return optimise, replan, search_s, asked


def test_replans_never_overrun_the_step_budget():
    rng = np.random.default_rng(0)
    replanned = 0
    for _ in range(300):
        clock = FakeClock()
        seconds = rng.uniform(0.3, 1.2)
        budget = WallClockBudget(seconds, clock=clock)
        optimise, replan, search_s, _ = make_step(rng, clock, budget)
        out = optimise_with_replans(0, optimise, replan, lambda p: True, budget, search_s, 5)
        replanned += out.replans
        assert clock.t <= seconds + 1e-12, (clock.t, seconds)
    assert replanned > 0  # the budget left room for replans on some steps


def test_each_replan_excludes_the_last_alternative_and_a_feasible_one_is_adopted():
    rng = np.random.default_rng(1)
    budget = CountBudget(10_000)
    optimise, replan, search_s, asked = make_step(rng, FakeClock(), budget, feasible_at=2)
    out = optimise_with_replans(0, optimise, replan, lambda p: True, budget, search_s, 3)
    assert asked == [0, 1]  # the second question excludes the first alternative
    assert (out.plan, out.replans) == (2, 2)
    assert out.opt.result.feasible_opt


def test_a_rejected_alternative_is_not_adopted_and_heuristic_mode_never_replans():
    rng = np.random.default_rng(2)
    budget = CountBudget(10_000)
    optimise, replan, search_s, asked = make_step(rng, FakeClock(), budget, feasible_at=1)
    out = optimise_with_replans(0, optimise, replan, lambda p: False, budget, search_s, 2)
    assert (out.plan, out.replans) == (0, 2)
    assert not out.opt.result.feasible_opt
    optimise, replan, search_s, asked = make_step(rng, FakeClock(), budget)
    out = optimise_with_replans(0, optimise, replan, lambda p: True, budget, 0.0, 2, enabled=False)
    assert out.replans == 0 and asked == []


def test_count_budget_bounds_the_replans():
    rng = np.random.default_rng(3)
    for _ in range(100):
        budget = CountBudget(int(rng.integers(1, 40)))
        optimise, replan, _, _ = make_step(rng, FakeClock(), budget)
        optimise_with_replans(0, optimise, replan, lambda p: True, budget, 0.0, 5)
        # each optimisation's first prediction is unconditional, but a replan starts only
        # when two integrations still fit
        assert budget.integrations <= budget.max_integrations
