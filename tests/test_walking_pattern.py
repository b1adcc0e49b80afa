"""The walking pattern (eq. 1) and the control law (eq. 10) in pure kinematics."""

import numpy as np
import pytest

from optimizer.rollout import rollout
from planner.footstep_plan import Foothold
from planner.mass_model import mass_model_from_robot
from planner.swing_parameters import SwingParameters
from planner.walking_pattern import (
    MovementParams,
    StepParams,
    WalkingConfig,
    standing_state,
    traj,
)
from robot.control_law import ControlLaw
from robot.kinematics import mj_to_pin_q
from robot.model import home_qpos
from robot.multibody_zmp import zmp_along

DT = 0.0015
CONFIG = WalkingConfig()


def start(law):
    q = mj_to_pin_q(home_qpos())
    law.kinematics(q)
    feet = {
        f: Foothold(f, *law.data.oMf[law.sole_frames[k]].translation, 0.0)
        for k, f in enumerate(("left", "right"))
    }
    return q, standing_state(0.0, law.com_m.copy(), feet, CONFIG)


def straight_steps(state, n, length=0.3, step_time=0.8, dz=0.03):
    steps, foot = [], "left"
    x = state.feet["left"].x
    for _ in range(n):
        x += length
        y = state.feet[foot].y
        steps.append(
            StepParams(
                Foothold(foot, x, y, 0.0, 0.0),
                step_time,
                MovementParams.from_swing(SwingParameters(dz, 0.0, CONFIG.com_height_m)),
            )
        )
        foot = "right" if foot == "left" else "left"
    return steps


def walk(masses, n_steps=6):
    """Kinematic rollout at 1.5 ms over n_steps (replanning before every step)."""
    law = ControlLaw()
    q, state = start(law)
    steps = straight_steps(state, n_steps + 2)
    segments, errs = [], []
    for k in range(n_steps):
        pattern = traj(state, steps[k : k + 3], CONFIG, masses)
        r = rollout(law, q, pattern, DT)
        # the uniform part of the grid (the last interval may be shorter)
        uniform = np.isclose(np.diff(r.t_s), DT)
        n = int(np.argmin(uniform)) if not uniform.all() else uniform.size
        segments.append((r.q[: n + 1], pattern.sample(r.t_s[: n + 1]).cop_m))
        errs.append(r.task_error)
        q = r.q[-1]
        state = pattern.end_state()
    return law, segments, np.vstack(errs)


@pytest.fixture(scope="module")
def masses():
    return mass_model_from_robot()


def test_controller_tracks_walking_pattern_to_under_a_millimetre(masses):
    _, _, err = walk(masses, n_steps=4)
    pos_rows = np.r_[0:3, 6:9, 12:15]
    rot_rows = np.r_[3:6, 9:12, 15:18]
    assert np.abs(err[:, pos_rows]).max() < 1e-3
    assert np.abs(err[:, rot_rows]).max() < 1e-3


def test_three_mass_model_zmp_closer_than_single_mass(masses):
    """ZMP of the planned whole-body motion (multibody model) against the reference CoP."""
    results = {}
    for name, m in (("three-mass", masses), ("single-mass", masses.single_mass())):
        law, segments, _ = walk(m, n_steps=5)
        e = np.concatenate(
            [
                np.linalg.norm(zmp_along(law.model, qs, DT) - cops[1:-1], axis=1)
                for qs, cops in segments
            ]
        )
        # The collocation imposes the balance ODE from the first interior knot on (20 ms):
        # starting from rest, the first knot interval's acceleration is free. Skip it.
        e = e[int(CONFIG.knot_spacing_s / DT) :]
        results[name] = float(np.sqrt(np.mean(e**2)))
    print(f"ZMP-to-reference RMS: {results}")
    assert results["three-mass"] < 0.7 * results["single-mass"]
    assert results["three-mass"] < 0.03


def test_pattern_boundary_values(masses):
    law = ControlLaw()
    _, state = start(law)
    steps = straight_steps(state, 3)
    p = traj(state, steps, CONFIG, masses)
    s0 = p.sample(np.array([p.t_start_s]))
    np.testing.assert_allclose(s0.com_pos_m[0], state.com_pos_m, atol=1e-9)
    np.testing.assert_allclose(s0.com_vel_mps[0], 0.0, atol=1e-9)
    end = p.sample(np.array([p.t_end_s]))
    f = steps[0].foothold
    np.testing.assert_allclose(end.foot_pos_m[0, 0], [f.x, f.y, f.z], atol=1e-9)
    np.testing.assert_allclose(end.foot_vel_mps[0, 0], 0.0, atol=1e-9)
    # the first step from standing: long double support, then (1 - ds) T of swing
    assert p.t_end_s - p.t_swing_start_s == pytest.approx(
        CONFIG.quantize(0.8 * (1 - CONFIG.double_support_fraction))
    )
    # the next pattern starts where this one ends (CoM position and velocity continuous)
    nxt = traj(p.end_state(), steps[1:], CONFIG, masses)
    a = nxt.sample(np.array([nxt.t_start_s]))
    np.testing.assert_allclose(a.com_pos_m[0], end.com_pos_m[0], atol=1e-9)
    np.testing.assert_allclose(a.com_vel_mps[0], end.com_vel_mps[0], atol=1e-9)
    # in single support the reference CoP stays on the stance foot's support point
    t = np.linspace(p.t_swing_start_s, p.t_end_s - 1e-6, 50)
    cop = p.sample(t).cop_m
    stance = state.feet["right"]
    np.testing.assert_allclose(
        cop, [[stance.x + CONFIG.support_point_forward_m, stance.y]] * 50, atol=1e-9
    )


def test_swing_parameters_change_only_the_swing(masses):
    law = ControlLaw()
    _, state = start(law)
    low = straight_steps(state, 3, dz=0.03)
    high = straight_steps(state, 3, dz=0.10)
    p_low, p_high = traj(state, low, CONFIG, masses), traj(state, high, CONFIG, masses)
    t = np.linspace(p_low.t_swing_start_s, p_low.t_end_s, 101)
    a, b = p_low.sample(t), p_high.sample(t)
    mid = 50
    assert b.foot_pos_m[mid, 0, 2] - a.foot_pos_m[mid, 0, 2] == pytest.approx(0.07, abs=2e-3)
    np.testing.assert_allclose(a.foot_pos_m[:, 1], b.foot_pos_m[:, 1])  # stance untouched
    np.testing.assert_allclose(a.cop_m, b.cop_m)
