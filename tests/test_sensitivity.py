"""Forward sensitivities (eq. 15) against finite differences: df/dx at random states, and
dH_opt/dp of the predicted cost on flat steps and on steps over a bar (collision terms active).
"""

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from optimizer.gradient import AnalyticGradient, FiniteDifferenceGradient, fd_gradient
from optimizer.parameterization import KinematicBounds, make_parameterization
from optimizer.prediction import PREDICTION_DT_S, Predictor
from optimizer.rollout import fill_reference
from optimizer.sensitivity import (
    ForwardSensitivity,
    ReferenceSensitivity,
    cost_gradient,
    movement_jacobian,
    reference_sensitivity,
)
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
from robot.collision_model import CollisionModel
from robot.control_law import ControlConfig, ControlLaw, TaskReference
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import home_qpos
from scenes import parse_scene

STEP_M = 0.45  # step length: the bar fits between lift-off and touch-down
BAR = {"name": "bar", "shape": "box", "size": [0.04, 0.2, 0.03], "pos": [0.29, 0.095, 0.015]}
# a post beside the left arm (forearm at y = 0.275 m at home): upper-body pairs active
POST = {"name": "post", "shape": "box", "size": [0.1, 0.1, 1.6], "pos": [0.25, 0.41, 0.8]}
FD_H = 1e-5  # central differences of the whole prediction (parameter units, m)
# With active pairs the witness features can switch within 1e-5 m of p (the distance stays
# C1, its second derivative jumps), which biases a 1e-5 difference by up to 1 %: 1e-6 there.
FD_H_PAIRS = 1e-6
GRAD_RTOL = 1e-3  # the brief's tolerance; measured ~1e-6 (the CoM rows' forward FD)
BLOCK_RTOL = 1e-5  # df/dx against central differences; measured 1e-11 .. 4e-7


@pytest.fixture(scope="module")
def model():
    return load_pin_model()


@pytest.fixture(scope="module")
def bar_scene(tmp_path_factory):
    return parse_scene(
        {
            "start": {"pose": [-1.0, 0.0, 0.0]},
            "goal": {"pose": [4.0, 0.0, 0.0], "velocity": 0.3},
            "obstacles": [BAR],
        },
        source="t",
        folder=tmp_path_factory.mktemp("scene"),
    )


@pytest.fixture(scope="module")
def post_scene(tmp_path_factory):
    return parse_scene(
        {
            "start": {"pose": [-1.0, 0.0, 0.0]},
            "goal": {"pose": [4.0, 0.0, 0.0], "velocity": 0.3},
            "obstacles": [BAR, POST],
        },
        source="t",
        folder=tmp_path_factory.mktemp("scene"),
    )


class Case:
    """One step (left foot, STEP_M forward, then the right) from home, parameterised."""

    def __init__(self, model, scene, pname, config=None, dz_m=0.09):
        config = config if config is not None else ControlConfig()
        self.law = ControlLaw(config, model, collision=CollisionModel(model, scene))
        self.predictor = Predictor(self.law)
        self.q0 = mj_to_pin_q(home_qpos())
        self.law.kinematics(self.q0)
        feet = {}
        for k, foot in enumerate(("left", "right")):
            M = self.law.data.oMf[self.law.sole_frames[k]]
            feet[foot] = Foothold(
                foot, *M.translation, math.atan2(M.rotation[1, 0], M.rotation[0, 0])
            )
        self.walking = cfg = WalkingConfig()
        self.masses = mass_model_from_robot(model)
        state = standing_state(0.0, self.law.com_m.copy(), feet, cfg)
        self.state = dataclasses.replace(state, standing=False)
        movement = MovementParams.from_swing(SwingParameters(dz_m, 0.0, 0.86))
        lf, rf = feet["left"], feet["right"]
        self.steps = (
            StepParams(Foothold("left", lf.x + STEP_M, lf.y, 0.0, 0.0), 0.8, movement),
            StepParams(Foothold("right", rf.x + 2 * STEP_M, rf.y, 0.0, 0.0), 0.8, movement),
        )
        self.param = make_parameterization(pname, cfg, KinematicBounds.from_robot(model))
        self.sensitivity = ForwardSensitivity(self.predictor)

    def apply(self, p):
        return self.param.apply(p, self.steps[0])

    def pattern_of(self, p):
        return traj(self.state, (self.apply(p), self.steps[1]), self.walking, self.masses)

    def p0(self):
        return self.param.initial(self.steps[0])

    def value_pass(self, p):
        """Cost and active pair sets of the prediction at p (no sensitivities)."""
        pattern = self.pattern_of(p)
        n = int(round((pattern.t_end_s - pattern.t_start_s) / 0.009)) + 2
        empty = ReferenceSensitivity(np.zeros((n, 9, 0)), np.zeros((n, 18, 0)))
        return self.sensitivity.run(self.q0, pattern, empty)


def _random_p(case, rng, scale_m=0.01):
    """A random set around the nominal one: every component +- scale_m."""
    return case.p0() + rng.uniform(-scale_m, scale_m, case.p0().size)


def _central_fd(fn, p, h=FD_H):
    grad = np.empty(p.size)
    for j in range(p.size):
        e = np.zeros(p.size)
        e[j] = h
        grad[j] = (fn(p + e) - fn(p - e)) / (2.0 * h)
    return grad


# ------------------------------------------------------------------ the building block
@pytest.mark.parametrize("seed", [0, 1])
def test_velocity_derivatives_match_finite_differences(model, post_scene, seed):
    """dv and d offset_rate w.r.t. q (tangent space), offset, previous rate, v_prev, w_d, wd_d.

    Activation distance 0.15 m so that self pairs (capsules, boxes), the bar (swing leg) and
    the post (upper body, the nullspace's obstacle term) are active.
    """
    rng = np.random.default_rng(seed)
    case = Case(model, post_scene, "n3", ControlConfig(activation_distance_m=0.15))
    law, sens = case.law, case.sensitivity
    pattern = case.pattern_of(case.p0())
    pred = case.predictor.predict(case.q0, pattern)
    swing = np.flatnonzero(np.isfinite(pred.min_env_distance_m))
    i = int(rng.choice(swing))
    ref = TaskReference()
    fill_reference(pattern.sample(pred.t_s[:-1]), i, ref)
    nv = model.nv
    q = pin.integrate(model, pred.q[i], 0.02 * rng.normal(size=nv) * (law.J.any(axis=0)))
    offset = 0.01 * rng.normal(size=6)
    rate = 0.02 * rng.normal(size=6)
    v_prev = 0.3 * rng.normal(size=nv)

    def set_state(off, rt, vp):
        law.offset[:], law.offset_rate[:], law.v_prev[:] = off, rt, vp
        law._offset_swing, law._offset_phase = ref.swing, ref.swing_phase

    sizes = (nv, 6, 6, nv, 9, 18)
    dirs = [rng.normal(size=(s, 6)) for s in sizes]
    dirs[0][law.held_dofs] = 0.0  # held joints never move (their sensitivities stay 0)
    for b in range(6):  # column b perturbs block b only
        for d in range(6):
            if d != b:
                dirs[d][:, b] = 0.0

    def f(x):
        r = ref.copy()
        r.pos[:] += x[4]
        r.vel[:] += x[5]
        set_state(offset + x[1], rate + x[2], v_prev + x[3])
        v = law.velocity(pin.integrate(model, q, x[0]), r, PREDICTION_DT_S).copy()
        return v, law.offset_rate.copy()

    set_state(offset, rate, v_prev)
    state = sens.tangent.capture(ref)
    law.velocity(q, ref, PREDICTION_DT_S)
    sens.tangent.distances(ref, state)
    assert len(state.self_pairs) > 0 and len(state.env_pairs) > 0 and len(state.body_pairs) > 0
    dv, d_rate = sens.tangent(q, ref, state, *dirs)
    h = 1e-6
    for b, name in enumerate(("q", "offset", "rate_prev", "v_prev", "w_d", "wd_d")):
        vp, rp = f([h * d[:, b] for d in dirs])
        vm, rm = f([-h * d[:, b] for d in dirs])
        fd_v, fd_r = (vp - vm) / (2 * h), (rp - rm) / (2 * h)
        if name == "rate_prev":
            # the reference uses the rate of the same call: the previous one has no effect
            assert np.linalg.norm(fd_v) < 1e-9 and np.linalg.norm(dv[:, b]) < 1e-9
            continue
        err_v = np.linalg.norm(dv[:, b] - fd_v) / np.linalg.norm(fd_v)
        assert err_v < BLOCK_RTOL, (name, err_v)
        err_r = np.linalg.norm(d_rate[:, b] - fd_r)
        assert err_r <= BLOCK_RTOL * max(np.linalg.norm(fd_r), 1e-9), (name, err_r)


def test_reference_sensitivity_matches_pattern_differences(model):
    """Swing rows (analytic) and CoM rows (FD): all rows of w_d, wd_d against central FD."""
    case = Case(model, None, "n7")
    rng = np.random.default_rng(5)
    p = _random_p(case, rng)
    pattern = case.pattern_of(p)
    t = np.arange(pattern.t_start_s, pattern.t_end_s, 0.009)
    d_ref = reference_sensitivity(case.pattern_of, p, movement_jacobian(case.apply, p), t)
    h = 1e-5
    for j in range(p.size):
        e = np.zeros(p.size)
        e[j] = h
        sp, sm = case.pattern_of(p + e).sample(t), case.pattern_of(p - e).sample(t)
        pos = lambda s: np.concatenate([s.com_pos_m, s.foot_pos_m.reshape(-1, 6)], axis=1)  # noqa: E731
        fd_pos = (pos(sp) - pos(sm)) / (2 * h)
        fd_com_vel = (sp.com_vel_mps - sm.com_vel_mps) / (2 * h)
        fd_foot_vel = (sp.foot_vel_mps - sm.foot_vel_mps) / (2 * h)
        scale = max(np.abs(fd_pos).max(), 1e-3)
        np.testing.assert_allclose(d_ref.d_pos[:, :, j], fd_pos, atol=1e-3 * scale)
        np.testing.assert_allclose(d_ref.d_vel[:, 0:3, j], fd_com_vel, atol=1e-3 * scale / 0.1)
        np.testing.assert_allclose(d_ref.d_vel[:, 6:9, j], fd_foot_vel[:, 0], atol=1e-6)
        np.testing.assert_allclose(d_ref.d_vel[:, 12:15, j], fd_foot_vel[:, 1], atol=1e-6)


def test_pass_reproduces_the_prediction(model, bar_scene):
    case = Case(model, bar_scene, "n7")
    p = case.p0()
    res = cost_gradient(case.sensitivity, case.q0, case.pattern_of, case.apply, p)
    pred = case.predictor.predict(case.q0, case.pattern_of(p))
    assert res.cost == pytest.approx(pred.cost, rel=1e-13)
    np.testing.assert_allclose(res.q, pred.q, atol=1e-13)


# ------------------------------------------------------------------ dH_opt/dp
@pytest.mark.parametrize("pname", ["n3", "n7"])
def test_gradient_flat(model, pname):
    case = Case(model, None, pname)
    rng = np.random.default_rng(11)
    for _ in range(2):
        p = _random_p(case, rng)
        res = cost_gradient(case.sensitivity, case.q0, case.pattern_of, case.apply, p)
        fd = _central_fd(lambda x: case.predictor.predict(case.q0, case.pattern_of(x)).cost, p)
        assert np.all(res.n_active == 0)
        err = np.abs(res.grad - fd) / np.linalg.norm(fd)
        assert err.max() < GRAD_RTOL, (res.grad, fd)


@pytest.mark.parametrize("pname", ["n3", "n7"])
def test_gradient_with_collision_terms(model, bar_scene, pname):
    """A bar under the swing path: >= 20 % of the steps with an active pair, same pair sets
    at p +- h (checked), so the cost is differentiable there."""
    # d_a = 8 cm: the avoidance keeps the swing leg ~3 cm further than d_a = 5 cm would
    case = Case(model, bar_scene, pname, ControlConfig(activation_distance_m=0.08), dz_m=0.085)
    env = case.law.collision.pair_mask("env")
    rng = np.random.default_rng(12)
    for _ in range(2):
        p = _random_p(case, rng, 0.005)  # clearance 8-9 cm over a 3 cm bar
        res = cost_gradient(case.sensitivity, case.q0, case.pattern_of, case.apply, p)
        assert np.mean(res.n_active > 0) >= 0.2
        env_active = np.mean([bool(env[list(a)].any()) for a in res.active_pairs])
        assert env_active >= 0.2, env_active
        assert res.approximate_pairs == 0 and not res.singular
        fd = np.empty(p.size)
        for j in range(p.size):
            e = np.zeros(p.size)
            e[j] = FD_H_PAIRS
            plus, minus = case.value_pass(p + e), case.value_pass(p - e)
            assert plus.active_pairs == res.active_pairs == minus.active_pairs
            fd[j] = (plus.cost - minus.cost) / (2 * FD_H_PAIRS)
        err = np.abs(res.grad - fd) / np.linalg.norm(fd)
        assert err.max() < GRAD_RTOL, (res.grad, fd)


# ------------------------------------------------------------------ providers
def test_fd_gradient_forward_and_at_the_bound():
    a = np.array([1.0, -2.0, 3.0])
    lo, hi = np.zeros(3), np.array([1.0, 1.0, 0.5])
    p = np.array([0.2, 0.3, 0.5])  # the last at its upper bound: a backward step
    grad = fd_gradient(lambda x: float(a @ x), p, lo, hi, 1e-3)
    np.testing.assert_allclose(grad, a, rtol=1e-9)
    with pytest.raises(ValueError, match="step"):
        fd_gradient(lambda x: 0.0, p, lo, hi, 0.0)


def test_providers_agree(model):
    case = Case(model, None, "n3")
    p = case.p0()

    def predict(x):
        return case.predictor.predict(case.q0, case.pattern_of(x))

    lo, hi = p - 0.05, p + 0.05
    cost = predict(p).cost
    fd = FiniteDifferenceGradient(predict, step=1e-5)(p, cost, lo, hi)
    an = AnalyticGradient(case.sensitivity, case.q0, case.pattern_of, case.apply)(p, cost, lo, hi)
    assert fd.integrations == 3 and an.integrations == 1
    np.testing.assert_allclose(an.grad, fd.grad, rtol=1e-3, atol=1e-3 * np.abs(fd.grad).max())


def test_velocity_derivatives_with_clamped_joints(model):
    """The clamp at the joint limits in the tangent: two joints stopped at a bound half way
    through their step (dv_c = -dq_c / dt, the rest re-solved with the swing foot's
    orientation rows weighted), against central differences of the law."""
    rng = np.random.default_rng(3)
    case = Case(model, None, "n3")
    law, sens = case.law, case.sensitivity
    pattern = case.pattern_of(case.p0())
    pred = case.predictor.predict(case.q0, pattern)
    i = int(np.flatnonzero(pattern.sample(pred.t_s[:-1]).swing_foot >= 0)[10])
    ref = TaskReference()
    fill_reference(pattern.sample(pred.t_s[:-1]), i, ref)
    q = pred.q[i]
    dt = PREDICTION_DT_S
    law.reset()
    v = law.velocity(q, ref, dt).copy()
    lim = law.limits
    moving = np.argsort(-np.abs(v[6:]) * lim.limited)[:2]
    for j in moving:  # the bound half way through the step
        if v[6 + j] > 0:
            lim.hi[j] = q[7 + j] + 0.5 * dt * v[6 + j]
        else:
            lim.lo[j] = q[7 + j] + 0.5 * dt * v[6 + j]
    nv = model.nv
    dq = rng.normal(size=(nv, 3))
    dq[law.held_dofs] = 0.0
    zeros6, zeros_v = np.zeros((6, 3)), np.zeros((nv, 3))

    def f(x):
        law.reset()
        law.offset_rate[:] = 0.0
        out = law.velocity(pin.integrate(model, q, x), ref, dt).copy()
        return out

    law.reset()
    state = sens.tangent.capture(ref)
    law.velocity(q, ref, dt)
    assert law.n_clamped == 2 and set(np.flatnonzero(lim.clamped) - 6) == set(moving)
    sens.tangent.distances(ref, state)
    dv, _ = sens.tangent(
        q, ref, state, dq, zeros6, zeros6, zeros_v, np.zeros((9, 3)), np.zeros((18, 3))
    )
    h = 1e-6
    for b in range(3):
        fd = (f(h * dq[:, b]) - f(-h * dq[:, b])) / (2 * h)
        err = np.linalg.norm(dv[:, b] - fd) / np.linalg.norm(fd)
        assert err < BLOCK_RTOL, err
