"""The loop's optimiser uses the gradient it is asked for (`lola run --gradient fd|analytic`)."""

import dataclasses

import numpy as np
import pytest
from home_stance import home_footholds

import optimizer.optimize_step as optimize_step
from optimizer.budget import CountBudget
from optimizer.gradient import ANALYTIC_GRADIENT_COST, AnalyticGradient
from optimizer.sensitivity import cost_gradient
from optimizer.step_optimizer import StepOptimizer, StepOptimizerConfig
from planner.footstep_plan import Foothold
from planner.mass_model import mass_model_from_robot
from planner.planning_unit import StepPlan
from planner.swing_parameters import SwingParameters
from planner.walking_pattern import MovementParams, StepParams, WalkingConfig, standing_state
from robot.control_law import ControlConfig, ControlLaw
from robot.kinematics import load_pin_model

STEP_M = 0.35
BUDGET = 40  # integrations: room for a few gradients of either kind


@pytest.fixture(scope="module")
def setting():
    """A flat step forward from home: the ideal model, the state and the plan."""
    model = load_pin_model()
    law = ControlLaw(ControlConfig(), model)
    q0, feet = home_footholds(law)
    walking = WalkingConfig()
    state = dataclasses.replace(
        standing_state(0.0, law.com_m.copy(), feet, walking), standing=False
    )
    # a level swing (dz nominal): the base set n3 (a raised one would add pitch, toe-off)
    move = MovementParams.from_swing(SwingParameters(0.03, 0.0, 0.87))
    lf, rf = feet["left"], feet["right"]
    params = (
        StepParams(Foothold("left", lf.x + STEP_M, lf.y, 0.0, 0.0), 0.8, move),
        StepParams(Foothold("right", rf.x + 2 * STEP_M, rf.y, 0.0, 0.0), 0.8, move),
    )
    plan = StepPlan(None, None, params, 0.0, False)
    return model, walking, mass_model_from_robot(model), q0, state, plan


def run(setting, gradient, monkeypatch):
    """One optimisation with `gradient`; which gradient functions it called."""
    model, walking, masses, q0, state, plan = setting
    law = ControlLaw(ControlConfig(), model)
    config = StepOptimizerConfig(gradient=gradient, deterministic=True, max_integrations=BUDGET)
    opt = StepOptimizer(law, walking, masses, config)
    calls = {"fd": 0, "analytic": []}
    fd, analytic = optimize_step.fd_gradient, AnalyticGradient.__call__

    def fd_spy(*args, **kwargs):
        calls["fd"] += 1
        return fd(*args, **kwargs)

    def analytic_spy(self, p, *args):
        est = analytic(self, p, *args)
        calls["analytic"].append((p.copy(), est.grad.copy(), self))
        return est

    monkeypatch.setattr(optimize_step, "fd_gradient", fd_spy)
    monkeypatch.setattr(AnalyticGradient, "__call__", analytic_spy)
    out = opt.run(q0, state, plan, CountBudget(BUDGET))
    monkeypatch.undo()
    return out, calls


def test_the_loop_uses_the_gradient_it_is_asked_for(setting, monkeypatch):
    fd_out, fd_calls = run(setting, "fd", monkeypatch)
    an_out, an_calls = run(setting, "analytic", monkeypatch)
    assert fd_calls["fd"] >= 1 and not fd_calls["analytic"]
    assert an_calls["fd"] == 0 and len(an_calls["analytic"]) == an_out.result.iterations >= 1
    # each analytic gradient is eq. (15) at the iterate, charged ANALYTIC_GRADIENT_COST
    p, grad, provider = an_calls["analytic"][0]
    ref = cost_gradient(provider.sensitivity, provider.q0, provider.pattern_of, provider.apply, p)
    np.testing.assert_array_equal(grad, ref.grad)
    np.testing.assert_array_equal(p, an_out.result.p_ref)
    n_pred = len(an_out.result.integration_times_s)  # predictions only, the passes apart
    charge = ANALYTIC_GRADIENT_COST["n3"]  # the default parameterisation
    assert an_out.result.integrations == n_pred + charge * len(an_calls["analytic"])
    # different gradients, different paths (both descend from the same set)
    assert fd_out.result.cost_history[0] == an_out.result.cost_history[0]
    assert fd_out.params_opt != an_out.params_opt
    assert fd_out.result.cost_history != an_out.result.cost_history


def test_every_parameterisation_has_a_measured_analytic_charge():
    from optimizer.parameterization import PARAMETERIZATIONS

    assert set(ANALYTIC_GRADIENT_COST) == set(PARAMETERIZATIONS)
    assert all(isinstance(c, int) and c >= 1 for c in ANALYTIC_GRADIENT_COST.values())


def test_a_raised_step_optimises_the_pitch_and_the_toe_off_too(setting):
    """A raised swing (dz 6 cm): the loop's set is n3 + pitch + toe-off; with the analytic
    gradient the first three components are eq. (15)'s for n3 at the same pitch, the last
    two forward differences."""
    model, walking, masses, q0, state, plan = setting
    raised = MovementParams.from_swing(SwingParameters(0.06, 0.0, 0.87, 0.1, 0.05))
    plan = StepPlan(None, None, (dataclasses.replace(plan.params[0], movement=raised),
                                 plan.params[1]), 0.0, False)  # fmt: skip
    law = ControlLaw(ControlConfig(), model)
    config = StepOptimizerConfig(gradient="analytic", deterministic=True, max_integrations=40)
    opt = StepOptimizer(law, walking, masses, config)
    prob = opt.problem(q0, state, plan)
    assert prob.labels == ("dz", "dy", "H", "pitch", "toe_off")
    np.testing.assert_allclose(prob.p0[3:], [0.1, 0.05])
    assert prob.gradient_cost == ANALYTIC_GRADIENT_COST["n3"] + 2
    p = prob.p0
    est = prob.gradient(p, prob.predict(p).cost, prob.lo, prob.hi)
    base = opt.param

    def apply3(x):
        return base.apply(x, plan.params[0])

    def pattern3(x):
        from planner.walking_pattern import traj

        return traj(state, (apply3(x), plan.params[1]), walking, masses, stop_at_end=True)

    ref = cost_gradient(opt.sensitivity, q0, pattern3, apply3, p[:3])
    np.testing.assert_allclose(est.grad[:3], ref.grad, rtol=1e-12)
    fd = []
    for j in (3, 4):
        e = np.zeros(5)
        e[j] = 1e-4
        fd.append((prob.predict(p + e).cost - prob.predict(p).cost) / 1e-4)
    np.testing.assert_allclose(est.grad[3:], fd, rtol=1e-9)
