"""Swing pitch and toe-off in the pattern, the prescribed toes and the clamp at the joint
limits in the control law."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from optimizer.prediction import Predictor
from planner.foot_pitch import toe_off_offset_m
from planner.footstep_plan import Foothold
from planner.mass_model import mass_model_from_robot
from planner.swing_parameters import PITCH_FACTORS, SwingParameters
from planner.swing_spline import DEFAULT_SWING_SPLINE
from planner.walking_pattern import (
    MovementParams,
    StepParams,
    WalkingConfig,
    standing_state,
    traj,
)
from robot.control_law import ControlConfig, ControlLaw
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import TOE_AXIS_FORWARD_M, TOE_AXIS_UP_M, home_qpos

D = math.radians


@pytest.fixture(scope="module")
def model():
    return load_pin_model()


def _pattern(model, swing: SwingParameters, step_m: float = 0.35):
    law = ControlLaw(ControlConfig(), model)
    q0 = mj_to_pin_q(home_qpos())
    law.kinematics(q0)
    cfg = WalkingConfig()
    feet = {
        foot: Foothold(foot, *law.data.oMf[fid].translation, 0.0)
        for foot, fid in zip(("left", "right"), law.sole_frames, strict=True)
    }
    state = dataclasses.replace(
        standing_state(0.0, law.com_m.copy(), feet, cfg), standing=False
    )
    lf, rf = feet["left"], feet["right"]
    steps = (
        StepParams(
            Foothold("left", lf.x + step_m, lf.y, 0.0, 0.0), 0.8, MovementParams.from_swing(swing)
        ),
        StepParams(
            Foothold("right", rf.x + 2 * step_m, rf.y, 0.0, 0.0),
            0.8,
            MovementParams.from_swing(SwingParameters()),
        ),
    )
    return traj(state, steps, cfg, mass_model_from_robot(model)), q0


def test_toe_off_turns_the_foot_about_the_toe_axis():
    """The toe axis (F, U) in the sole frame stays where it is: o(theta) + R_y(theta) a = a."""
    theta = np.radians([0.0, 10.0, 25.0, 44.0])
    off, d_off = toe_off_offset_m(theta)
    a = np.array([TOE_AXIS_FORWARD_M, TOE_AXIS_UP_M])
    for th, o in zip(theta, off, strict=True):
        c, s = math.cos(th), math.sin(th)
        # R_y(theta) on (x, z): x' = c x + s z, z' = -s x + c z
        moved = o + np.array([c * a[0] + s * a[1], -s * a[0] + c * a[1]])
        np.testing.assert_allclose(moved, a, atol=1e-12)
    h = 1e-7
    fd = (toe_off_offset_m(theta + h)[0] - toe_off_offset_m(theta - h)[0]) / (2 * h)
    np.testing.assert_allclose(d_off, fd, atol=1e-7)


def test_swing_pitch_follows_its_factors_and_lands_level(model):
    amp = D(20.0)
    pattern, _ = _pattern(model, SwingParameters(0.1, 0.0, 0.88, amp, 0.0))
    t0, t1 = pattern.t_swing_start_s, pattern.t_end_s
    tau = np.asarray(DEFAULT_SWING_SPLINE.control_fractions)
    s = pattern.sample(np.concatenate([t0 + tau * (t1 - t0), [t1 - 1e-9]]))
    np.testing.assert_allclose(s.foot_pitch_rad[:3, 0], amp * np.asarray(PITCH_FACTORS), atol=1e-9)
    assert abs(s.foot_pitch_rad[3, 0]) < 1e-6 and abs(s.foot_pitch_rate_radps[3, 0]) < 1e-4
    assert np.all(s.foot_pitch_rad[:, 1] == 0.0)  # the stance foot stays level


def test_toe_off_keeps_the_toe_segment_on_the_ground(model):
    """A 25 degree toe-off predicted with the control law: the heel rises by about F sin(25),
    the toe segment stays level and in place (the toe joint turns the other way)."""
    angle = D(25.0)
    pattern, q0 = _pattern(model, SwingParameters(0.03, 0.0, 0.88, 0.0, angle))
    law = ControlLaw(ControlConfig(), model)
    pred = Predictor(law).predict(q0, pattern)
    data = model.createData()
    toe_body = model.getFrameId("left_toe", pin.BODY)
    sole = law.sole_frames[0]
    t_lift = pattern.t_swing_start_s
    before = pred.t_s[:-1] < t_lift - 1e-9
    z_toe, pitch_toe, z_heel = [], [], []
    for q in pred.q[:-1][before]:
        pin.framesForwardKinematics(model, data, q)
        toe = data.oMf[toe_body]
        z_toe.append(toe.translation[2])
        pitch_toe.append(math.asin(-toe.rotation[2, 0]))
        z_heel.append(data.oMf[sole].translation[2])
    assert max(z_heel) - z_heel[0] > 0.8 * TOE_AXIS_FORWARD_M * math.sin(angle)
    assert max(z_toe) - min(z_toe) < 0.003
    assert max(abs(p) for p in pitch_toe) < D(1.0)
    assert pred.feasible, pred.reason


def test_the_clamp_keeps_joints_inside_their_margined_ranges(model):
    """A swing foot lifted far behind the body: without the clamp the knee leaves its
    margined range, with it every joint stays inside and the verdict names the joint limit."""
    swing = SwingParameters(0.28, -0.15, 0.88, 0.0, 0.0)
    pattern, q0 = _pattern(model, swing, step_m=0.05)
    law = ControlLaw(ControlConfig(), model)
    predictor = Predictor(law)
    clamped = predictor.predict(q0, pattern)
    assert predictor.joint_excess_rad(clamped.q).max() <= 1e-9
    assert clamped.clamped_steps
    limits = law.limits
    limits.limited[:] = False  # the clamp switched off
    free = Predictor(law).predict(q0, pattern)
    assert predictor.joint_excess_rad(free.q).max() > D(1.0)
    assert not clamped.feasible and clamped.reason == "joint_limit"
