"""The prediction integrates the controller's own law: at 1.5 ms it is the controller."""

import numpy as np

from optimizer.prediction import PredictionConfig, Predictor
from optimizer.rollout import fill_reference
from planner.footstep_plan import Foothold
from planner.mass_model import mass_model_from_robot
from planner.swing_parameters import SwingParameters
from planner.walking_pattern import MovementParams, StepParams, WalkingConfig, standing_state, traj
from robot.control_law import ControlConfig, ControlLaw, TaskReference
from robot.kinematics import mj_to_pin_q
from robot.model import home_qpos, load_model
from sim.controller import CONTROL_PERIOD_S, WholeBodyController

CONFIG = WalkingConfig()


def first_pattern(law, step_time):
    q = mj_to_pin_q(home_qpos())
    law.kinematics(q)
    feet = {
        f: Foothold(f, *law.data.oMf[law.sole_frames[k]].translation, 0.0)
        for k, f in enumerate(("left", "right"))
    }
    state = standing_state(0.0, law.com_m.copy(), feet, CONFIG)
    move = MovementParams.from_swing(SwingParameters(0.05, 0.01, 0.88))
    steps = [
        StepParams(
            Foothold("left", feet["left"].x + 0.3, feet["left"].y, 0.0, 0.0), step_time, move
        ),
        StepParams(
            Foothold("right", feet["right"].x + 0.6, feet["right"].y, 0.0, 0.0), step_time, move
        ),
    ]
    return q, traj(state, steps, CONFIG, mass_model_from_robot())


def test_prediction_at_control_rate_reproduces_the_controller():
    law = ControlLaw(ControlConfig())
    q0, pattern = first_pattern(law, step_time=0.801)  # a whole number of 1.5 ms ticks
    pred = Predictor(ControlLaw(ControlConfig()), PredictionConfig(dt_s=CONTROL_PERIOD_S))
    prediction = pred.predict(q0, pattern)
    controller = WholeBodyController(law, load_model(), q0, CONTROL_PERIOD_S)
    times = pattern.control_times(CONTROL_PERIOD_S)
    samples = pattern.sample(times)
    ref = TaskReference()
    qs = [controller.q.copy()]
    for i in range(times.size):
        fill_reference(samples, i, ref)
        controller.tick(ref)
        qs.append(controller.q.copy())
    qs = np.array(qs)
    assert qs.shape == prediction.q.shape
    np.testing.assert_allclose(prediction.q, qs, atol=1e-9, rtol=0)


def test_prediction_reports_cost_and_feasibility():
    law = ControlLaw(ControlConfig())
    q0, pattern = first_pattern(law, step_time=0.8)
    p = Predictor(ControlLaw(ControlConfig())).predict(q0, pattern)
    assert p.feasible and p.reason == "feasible"
    assert p.cost > 0 and set(p.cost_terms) == {"qd", "joint_limit", "collision"}
    # 9 ms steps over the step, the last one shorter
    assert np.allclose(np.diff(p.t_s)[:-1], 0.009)
    assert p.t_s[-1] == pattern.t_end_s
