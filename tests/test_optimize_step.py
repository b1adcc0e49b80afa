"""The anytime optimiser: budgets, re-initialisation, never worse than the initial set."""

import numpy as np
import pytest

from optimizer.budget import CountBudget, WallClockBudget
from optimizer.line_search import ArmijoConfig, armijo
from optimizer.optimize_step import OptimizerConfig, optimize
from optimizer.prediction import Prediction

LABELS = ("dz", "dy", "H")


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def fake_prediction(cost, feasible=True, reason="feasible", wall=0.01):
    z = np.zeros(1)
    return Prediction(
        np.zeros(2),
        np.zeros((2, 1)),
        float(cost),
        feasible,
        reason if not feasible else "feasible",
        z,
        z,
        np.zeros((1, 3)),
        np.zeros((1, 2, 3)),
        wall,
    )


def make_problem(rng, clock=None, infeasible_below_dz=None):
    """A random smooth cost over (dz, dy, H); each evaluation advances the fake clock."""
    center = rng.uniform([0.03, -0.05, 0.86], [0.15, 0.05, 0.9])
    scale = rng.uniform(1.0, 30.0, 3)
    wall = rng.uniform(0.005, 0.03)
    calls = []

    def predict(p):
        calls.append(p.copy())
        if clock is not None:
            clock.t += wall
        cost = 1.0 + float(np.sum(scale * (p - center) ** 2)) * 10
        if infeasible_below_dz is not None and p[0] < infeasible_below_dz:
            return fake_prediction(cost + 5.0, False, "collision", wall)
        return fake_prediction(cost, wall=wall)

    return predict, calls, wall


LO = np.array([0.02, -0.12, 0.8])
HI = np.array([0.3, 0.12, 0.93])
P0 = np.array([0.03, 0.0, 0.88])


def test_wall_clock_budget_never_overrun():
    rng = np.random.default_rng(0)
    for _ in range(200):
        clock = FakeClock()
        predict, calls, wall = make_problem(rng, clock)
        seconds = rng.uniform(2.5, 30.0) * wall
        budget = WallClockBudget(seconds, clock=clock)
        res = optimize(predict, P0, LO, HI, LABELS, budget)
        assert clock.t <= seconds + 1e-12, (clock.t, seconds)
        assert res.integrations == len(calls)


def test_count_budget_is_exact_and_deterministic():
    rng = np.random.default_rng(1)
    for _ in range(50):
        seed = int(rng.integers(1 << 30))
        runs = []
        for _ in range(2):
            predict, calls, _ = make_problem(np.random.default_rng(seed))
            budget = CountBudget(int(np.random.default_rng(seed).integers(2, 40)))
            res = optimize(predict, P0, LO, HI, LABELS, budget)
            assert len(calls) <= budget.max_integrations
            runs.append(res.p_opt)
        np.testing.assert_array_equal(runs[0], runs[1])


def test_chosen_set_never_costlier_than_initial():
    rng = np.random.default_rng(2)
    for _ in range(200):
        predict, _, _ = make_problem(rng)
        p0 = rng.uniform(LO, HI)
        res = optimize(predict, p0, LO, HI, LABELS, CountBudget(60))
        assert res.cost_opt <= res.cost_history[0] + 1e-12
        assert res.cost_opt <= res.cost_ref + 1e-12
        assert np.all(res.p_opt >= LO) and np.all(res.p_opt <= HI)
        # costs along the accepted iterations never rise
        assert np.all(np.diff(res.cost_history) <= 1e-12)
        assert res.accepted_steps >= 1


def test_reinitialisation_raises_the_swing_until_feasible():
    rng = np.random.default_rng(3)
    predict, _, _ = make_problem(rng, infeasible_below_dz=0.065)
    res = optimize(predict, P0, LO, HI, LABELS, CountBudget(60))
    assert not res.feasible_ref and res.reason_ref == "collision"
    assert res.reinit >= 1 and res.feasible_opt
    assert res.p_opt[0] >= 0.065


def test_no_feasible_set_is_reported():
    rng = np.random.default_rng(4)
    predict, _, _ = make_problem(rng, infeasible_below_dz=10.0)
    res = optimize(predict, P0, LO, HI, LABELS, CountBudget(60))
    assert not res.feasible_opt and res.iterations == 0
    np.testing.assert_array_equal(res.p_opt, res.p_ref)


def test_reinitialisation_leaves_the_replan_its_predictions():
    # nothing is feasible: the re-initialisation stops with `reinit_reserve` predictions of
    # the budget left, which the planner's alternative (optimizer.replan) needs
    rng = np.random.default_rng(4)
    for reserve in (0, 2, 5):
        predict, calls, _ = make_problem(rng, infeasible_below_dz=10.0)
        budget = CountBudget(12)
        cfg = OptimizerConfig(reinit_reserve=reserve)
        res = optimize(predict, P0, LO, HI, LABELS, budget, cfg)
        assert res.reinit == 12 - 1 - reserve and len(calls) == 12 - reserve
        assert budget.allows(reserve) and not budget.allows(reserve + 1)


def test_heuristic_mode_only_predicts():
    rng = np.random.default_rng(5)
    predict, calls, _ = make_problem(rng, infeasible_below_dz=0.065)
    res = optimize(predict, P0, LO, HI, LABELS, CountBudget(60), descend=False, reinitialise=False)
    assert len(calls) == 1 and res.reinit == 0 and res.iterations == 0
    assert not res.feasible_ref


def test_armijo_condition_holds_on_accepted_steps():
    rng = np.random.default_rng(6)
    cfg = ArmijoConfig(c=0.3, rho=0.5)
    for _ in range(100):
        a = rng.uniform(0.5, 20.0, 3)

        def f(p, a=a):
            return float(np.sum(a * p**2)), None

        p = rng.uniform(-1, 1, 3)
        g = 2 * a * p
        cost = f(p)[0]
        res = armijo(f, p, cost, g, -np.inf * np.ones(3), np.inf * np.ones(3), cfg)
        if res.accepted:
            assert res.cost <= cost - cfg.c * res.step_size * float(g @ g) + 1e-12


def test_bad_armijo_constants_are_rejected():
    with pytest.raises(ValueError, match="rho"):
        ArmijoConfig(rho=1.5)
    with pytest.raises(ValueError):
        OptimizerConfig(armijo=ArmijoConfig(c=0.0))


def test_first_armijo_step_moves_every_free_parameter():
    """dz's derivative dominates and points into its upper bound; H's range is 10x smaller.
    The first trial of the line search still moves dy and H (the box-scaled projected
    gradient), while a plain gradient step would move them by about 1e-3 of their range."""
    lo, hi = np.array([0.03, -0.1, 0.84]), np.array([0.2, 0.1, 0.88])
    p0 = np.array([0.2, 0.0, 0.86])  # dz at its upper bound
    weights = np.array([-500.0, 1.0, 1.0])  # dz wants to grow (blocked), dy and H to shrink
    trials = []

    def predict(p):
        trials.append(p.copy())
        return fake_prediction(10.0 + float(weights @ p) + 50.0 * float(np.sum((p - p0) ** 2)))

    def gradient(p, cost, lo_, hi_):
        from optimizer.gradient import GradientEstimate

        return GradientEstimate(weights + 100.0 * (p - p0), 1, 0.0, [])

    optimize(predict, p0, lo, hi, LABELS, CountBudget(3), gradient=gradient, gradient_cost=1)
    first = trials[1]  # trials[0] is the initial set's prediction
    moved = np.abs(first - p0) / (hi - lo)
    assert moved[0] == 0.0  # blocked by its bound
    assert moved[1] > 0.01 and moved[2] > 0.01, moved
