"""Tests for planner/com_collocation.py: collocation BVP solver and three-mass model."""

import dataclasses

import numpy as np
import pytest

from planner.com_collocation import (
    GRAVITY,
    CollocationError,
    KnotSpline,
    ThreeMassModel,
    natural_end_state,
    solve_collocation,
    solve_three_mass,
    trunk_from_com,
    zmp_of_point_masses,
)

MODEL = ThreeMassModel(m_trunk=45.0, m_leg=7.5)  # [kg]


# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------


def random_knots(rng, n, h_mean=0.02):
    """Non-uniform knots, spacing in [0.5, 1.5] * h_mean [s]."""
    h = h_mean * rng.uniform(0.5, 1.5, size=n)
    return np.concatenate([[0.0], np.cumsum(h)])  # (n + 1,)


def smooth_random(rng, t, n_terms=3, offset=0.0, scale=1.0, shape=()):
    """Sum of a few random sines over t, shape t.shape + shape."""
    out = np.full(t.shape + shape, offset, dtype=float)
    for _ in range(n_terms):
        freq = rng.uniform(0.2, 1.5, size=shape)
        phase = rng.uniform(0.0, 2 * np.pi, size=shape)
        amp = rng.uniform(-1.0, 1.0, size=shape) * scale / n_terms
        out += amp * np.sin(2 * np.pi * freq * t[..., None] + phase).reshape(out.shape)
    return out


def lipm_piecewise_linear(t, breaks, p_break, omega, e0, e_end):
    """Exact linear-inverted-pendulum solution x'' = omega^2 (x - p) for a continuous,
    piecewise-linear p (values p_break at times breaks, breaks[0] = 0, breaks[-1] = T).

    e = x - p solves e'' = omega^2 e on each piece; at a break e' jumps by minus the change
    of p's slope. The initial e'(0) is chosen so that e(0) = e0 and e(T) = e_end (the bounded
    solution). Returns x, x' at t, and x, x' at both ends.
    """
    slopes = np.diff(p_break) / np.diff(breaks)

    def propagate(de0, t_query):
        e, de = e0, de0
        x = np.empty_like(t_query)
        xd = np.empty_like(t_query)
        for j in range(len(slopes)):
            lo, hi = breaks[j], breaks[j + 1]
            sel = (t_query >= lo) & ((t_query < hi) | (j == len(slopes) - 1))
            s = t_query[sel] - lo
            ch, sh = np.cosh(omega * s), np.sinh(omega * s)
            p = p_break[j] + slopes[j] * s
            x[sel] = p + e * ch + de / omega * sh
            xd[sel] = slopes[j] + e * omega * sh + de * ch
            dt = hi - lo
            ch, sh = np.cosh(omega * dt), np.sinh(omega * dt)
            e, de = e * ch + de / omega * sh, e * omega * sh + de * ch
            if j + 1 < len(slopes):
                de -= slopes[j + 1] - slopes[j]
        return x, xd, e

    _, _, e_a = propagate(0.0, t[:0])
    _, _, e_b = propagate(1.0, t[:0])
    de0 = (e_end - e_a) / (e_b - e_a)
    x, xd, _ = propagate(de0, t)
    ends = np.array([breaks[0], breaks[-1]])
    x_end, xd_end, _ = propagate(de0, ends)
    return x, xd, x_end, xd_end


def walking_inputs(rng, knots, step_time=0.8):
    """Walking-like plan on the knots: legs step forward alternately with a vertical bump,
    the CoP moves piecewise linearly between the feet, the CoM height oscillates.

    Returns cop (n+1, 3), z_c (n+1,), zdd_c (n+1,), leg_pos (n+1, 2, 3), leg_acc (n+1, 2, 3).
    """
    t = knots
    n1 = t.size
    n_steps = int(t[-1] // step_time)
    hip_to_mass = 0.45  # leg mass above the foot [m]
    lengths = rng.uniform(0.2, 0.35, size=n_steps)  # [m]
    heights = rng.uniform(0.05, 0.15, size=n_steps)  # swing bump [m]
    width = 0.09 + 0.01 * rng.standard_normal(2)  # [m]
    foot_x = np.zeros((n1, 2))
    foot_xdd = np.zeros((n1, 2))
    foot_z = np.zeros((n1, 2))
    foot_zdd = np.zeros((n1, 2))
    ds = 0.1  # double support at each end of a step [s]
    for k in range(n_steps):
        leg = k % 2
        t0, t1 = k * step_time + ds, (k + 1) * step_time - ds
        dur = t1 - t0
        start = foot_x[:, leg].copy()
        phi = np.clip((t - t0) / dur, 0.0, 1.0)
        inside = (t > t0) & (t < t1)
        # Smooth step with zero velocity and acceleration at both ends.
        s = phi - np.sin(2 * np.pi * phi) / (2 * np.pi)
        sdd = np.where(inside, 2 * np.pi * np.sin(2 * np.pi * phi) / dur**2, 0.0)
        foot_x[:, leg] = start + lengths[k] * s
        foot_xdd[:, leg] += lengths[k] * sdd
        bump = np.where(inside, 0.5 * heights[k] * (1 - np.cos(2 * np.pi * phi)), 0.0)
        bumpdd = np.where(
            inside, 0.5 * heights[k] * (2 * np.pi / dur) ** 2 * np.cos(2 * np.pi * phi), 0.0
        )
        foot_z[:, leg] += bump
        foot_zdd[:, leg] += bumpdd
    leg_pos = np.zeros((n1, 2, 3))
    leg_acc = np.zeros((n1, 2, 3))
    leg_pos[:, :, 0] = foot_x
    leg_acc[:, :, 0] = foot_xdd
    leg_pos[:, 0, 1], leg_pos[:, 1, 1] = width[0], -width[1]
    leg_pos[:, :, 2] = hip_to_mass + foot_z
    leg_acc[:, :, 2] = foot_zdd

    # CoP: under the stance foot during single support, shifting during double support.
    way_t, way_x, way_y = [0.0], [0.0], [0.0]
    for k in range(n_steps):
        stance = 1 - k % 2
        sx = np.interp(k * step_time + ds, t, foot_x[:, stance])
        sy = leg_pos[0, stance, 1]
        way_t += [k * step_time + ds, (k + 1) * step_time - ds]
        way_x += [sx, sx + 0.02]
        way_y += [sy, sy]
    way_t.append(t[-1])
    way_x.append(foot_x[-1].mean())
    way_y.append(0.0)
    cop = np.zeros((n1, 3))
    cop[:, 0] = np.interp(t, way_t, way_x)
    cop[:, 1] = np.interp(t, way_t, way_y)

    w = 2 * np.pi / step_time
    z_c = 0.9 + 0.015 * np.cos(w * t)
    zdd_c = -0.015 * w**2 * np.cos(w * t)
    return cop, z_c, zdd_c, leg_pos, leg_acc


def solve_walking(model, knots, cop, z_c, zdd_c, leg_pos, leg_acc):
    start_pos = trunk_from_com(model, cop[0, :2], leg_pos[0])
    end_pos, end_vel = natural_end_state(model, cop[-1], leg_pos[-1])
    return solve_three_mass(
        model,
        knots,
        cop,
        z_c,
        zdd_c,
        leg_pos,
        leg_acc,
        start_pos=start_pos,
        start_vel=np.zeros(2),
        end_pos=end_pos,
        end_vel=end_vel,
    )


def multibody_zmp(model, sol):
    """ZMP of trunk + legs at the knots along a solution, (n + 1, 2)."""
    knots = sol.knots
    trunk = sol.trunk.evaluate(knots)
    n1 = knots.size
    pos = np.zeros((n1, 3, 3))
    acc = np.zeros((n1, 3, 3))
    pos[:, 0, :2], pos[:, 0, 2] = trunk.pos, sol.trunk_height
    acc[:, 0, :2], acc[:, 0, 2] = trunk.acc, sol.trunk_height_acc
    pos[:, 1:], acc[:, 1:] = sol.leg_pos, sol.leg_acc
    masses = np.array([model.m_trunk, model.m_leg, model.m_leg])
    return zmp_of_point_masses(pos, acc, masses, sol.cop[:, 2])


# ---------------------------------------------------------------------------------------------
# Generic collocation solver
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("sign", [-1.0, 1.0])  # pendulum-like (unstable) and oscillatory
def test_ode_residual_and_boundary_conditions(seed, sign):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(50, 200))
    t = random_knots(rng, n)
    alpha = smooth_random(rng, t, offset=1.0, scale=0.5)  # in [0.5, 1.5]
    gamma = sign * smooth_random(rng, t, offset=12.0, scale=6.0)
    tau = smooth_random(rng, t, scale=10.0, shape=(3,))  # (n + 1, 3)
    bc = rng.uniform(-1.0, 1.0, size=(4, 3))
    sp = solve_collocation(t, alpha, gamma, tau, *bc)

    st = sp.evaluate(t)
    x, xdd = st.pos[1:-1], st.acc[1:-1]  # (n - 1, 3)
    res = alpha[1:-1, None] * xdd + gamma[1:-1, None] * x - tau[1:-1]
    scale = np.abs(alpha[1:-1, None] * xdd) + np.abs(gamma[1:-1, None] * x) + np.abs(tau[1:-1])
    assert np.max(np.abs(res) / scale) < 1e-8

    np.testing.assert_allclose(sp.position(t[0]), bc[0], atol=1e-12)
    np.testing.assert_allclose(sp.velocity(t[0]), bc[1], atol=1e-9)
    np.testing.assert_allclose(sp.position(t[-1]), bc[2], atol=1e-12)
    np.testing.assert_allclose(sp.velocity(t[-1]), bc[3], atol=1e-9)
    np.testing.assert_allclose(sp.knot_values(), st.pos, atol=1e-12)
    np.testing.assert_allclose(sp.knot_second_derivatives(), st.acc, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_spline_is_c2_at_interior_knots(seed):
    rng = np.random.default_rng(100 + seed)
    t = random_knots(rng, 80)
    alpha = smooth_random(rng, t, offset=1.0, scale=0.5)
    gamma = -smooth_random(rng, t, offset=12.0, scale=6.0)
    tau = smooth_random(rng, t, scale=10.0, shape=(2,))
    sp = solve_collocation(t, alpha, gamma, tau, *rng.uniform(-1, 1, size=(4, 2)))

    delta = 1e-8  # [s]; jumps of a smooth function over 2 delta are O(delta)
    left = sp.evaluate(t[1:-1] - delta)
    right = sp.evaluate(t[1:-1] + delta)
    dense = sp.evaluate(np.linspace(t[0], t[-1], 5001))
    jerk = np.abs(np.diff(sp.knot_second_derivatives(), axis=0) / np.diff(t)[:, None]).max()
    for k, bound in enumerate(
        [np.abs(dense.vel).max(), np.abs(dense.acc).max(), jerk]  # max |x'|, |x''|, |x'''|
    ):
        tol = 4 * delta * bound + 1e-10
        assert np.max(np.abs(left[k] - right[k])) < tol, f"derivative {k} jumps"


def test_several_right_hand_sides_equal_separate_solves():
    rng = np.random.default_rng(7)
    t = random_knots(rng, 60)
    alpha = smooth_random(rng, t, offset=1.0, scale=0.5)
    gamma = -smooth_random(rng, t, offset=12.0, scale=6.0)
    tau = smooth_random(rng, t, scale=10.0, shape=(2,))
    bc = rng.uniform(-1.0, 1.0, size=(4, 2))
    both = solve_collocation(t, alpha, gamma, tau, *bc)
    for j in range(2):
        one = solve_collocation(t, alpha, gamma, tau[:, j], *bc[:, j])
        assert one.knot_values().shape == (t.size,)
        np.testing.assert_allclose(both.knot_values()[:, j], one.knot_values(), atol=1e-12)
        np.testing.assert_allclose(
            both.knot_second_derivatives()[:, j], one.knot_second_derivatives(), atol=1e-10
        )


@pytest.mark.parametrize("n", [1, 2, 3])
def test_few_segments_meet_boundary_conditions(n):
    rng = np.random.default_rng(n)
    t = random_knots(rng, n, h_mean=0.1)
    bc = rng.uniform(-1.0, 1.0, size=4)
    sp = solve_collocation(t, np.ones(n + 1), -10 * np.ones(n + 1), np.zeros(n + 1), *bc)
    ends = np.array([t[0], t[-1]])
    np.testing.assert_allclose(sp.position(ends), bc[[0, 2]], atol=1e-12)
    np.testing.assert_allclose(sp.velocity(ends), bc[[1, 3]], atol=1e-10)
    if n >= 2:
        st = sp.evaluate(t[1:-1])
        np.testing.assert_allclose(st.acc - 10 * st.pos, 0.0, atol=1e-10)


def test_cubic_solution_is_reproduced_exactly():
    # x = t^3 - t solves x'' + gamma x = tau with tau = 6 t + gamma (t^3 - t); a cubic lies in
    # the spline space, so collocation must return it up to rounding on any knots.
    rng = np.random.default_rng(3)
    t = random_knots(rng, 40, h_mean=0.05)
    gamma = -smooth_random(rng, t, offset=5.0, scale=2.0)
    exact = t**3 - t
    sp = solve_collocation(
        t, np.ones_like(t), gamma, 6 * t + gamma * exact, 0.0, -1.0, exact[-1], 3 * t[-1] ** 2 - 1
    )
    ts = np.linspace(t[0], t[-1], 777)
    np.testing.assert_allclose(sp.position(ts), ts**3 - ts, atol=1e-11)
    np.testing.assert_allclose(sp.velocity(ts), 3 * ts**2 - 1, atol=1e-10)
    np.testing.assert_allclose(sp.acceleration(ts), 6 * ts, atol=1e-9)


def test_bad_inputs_raise_with_the_bad_value():
    t = np.linspace(0.0, 1.0, 11)
    ones = np.ones(11)
    with pytest.raises(ValueError, match="strictly increasing"):
        solve_collocation(t[::-1], ones, -ones, ones, 0, 0, 0, 0)
    alpha = ones.copy()
    alpha[4] = 0.0
    with pytest.raises(ValueError, match=r"alpha\[4\]"):
        solve_collocation(t, alpha, -ones, ones, 0, 0, 0, 0)
    with pytest.raises(ValueError, match="tau must have shape"):
        solve_collocation(t, ones, -ones, ones[:-1], 0, 0, 0, 0)
    with pytest.raises(ValueError, match="start_vel"):
        solve_collocation(t, ones, -ones, np.ones((11, 2)), 0, np.zeros(3), 0, 0)
    sp = solve_collocation(t, ones, -ones, ones, 0, 0, 0, 0)
    with pytest.raises(ValueError, match="outside the spline's range"):
        sp.position(np.array([0.5, 1.2]))


def test_singular_system_raises_collocation_error():
    # Two unit segments: after eliminating M_0 and M_2 the 1x1 system reads
    # (3 - mc c) x_1 = r with mc = 2/3 - 2/12 and c = gamma / alpha. Computing mc in the
    # solver's order of operations makes the pivot exactly zero in floating point.
    mc = (1.0 + 1.0) / 3.0 - 1.0 / 12.0 - 1.0 / 12.0
    t = np.array([0.0, 1.0, 2.0])
    with pytest.raises(CollocationError, match="could not be solved|not finite") as info:
        solve_collocation(t, np.ones(3), np.full(3, 3.0 / mc), np.ones(3), 0, 0, 0, 0)
    np.testing.assert_array_equal(info.value.knots, t)


def test_knot_spline_validates_shapes():
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(ValueError, match="second_derivatives shape"):
        KnotSpline(t, np.zeros((5, 2)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="values must have shape"):
        KnotSpline(t, np.zeros(4), np.zeros(4))


# ---------------------------------------------------------------------------------------------
# Linear inverted pendulum: comparison with the closed-form solution
# ---------------------------------------------------------------------------------------------

Z0 = 0.9  # [m]
OMEGA = np.sqrt(GRAVITY / Z0)  # [1/s]
HORIZON = 2.4  # [s], a multiple of 20, 10 and 5 ms and of the CoP break times


def lipm_collocation(knots, cop_xy, start_pos, start_vel, end_pos, end_vel, seed=0):
    """Point-mass model (legs massless but moving) at constant height Z0."""
    rng = np.random.default_rng(seed)
    n1 = knots.size
    cop = np.zeros((n1, 3))
    cop[:, :2] = cop_xy
    model = ThreeMassModel(m_trunk=60.0, m_leg=0.0)
    legs = rng.standard_normal((n1, 2, 3))  # ignored: zero leg mass
    return solve_three_mass(
        model,
        knots,
        cop,
        np.full(n1, Z0),
        np.zeros(n1),
        legs,
        rng.standard_normal((n1, 2, 3)),
        start_pos=start_pos,
        start_vel=start_vel,
        end_pos=end_pos,
        end_vel=end_vel,
    )


def lipm_constant_error(h):
    p = np.array([0.1, -0.05])  # [m]
    a = np.array([0.002, -0.001])  # cosh amplitude [m]
    b = np.array([0.001, 0.0015])  # sinh amplitude [m]

    def exact(t):
        s = OMEGA * (t - HORIZON / 2)
        x = p + a * np.cosh(s)[:, None] + b * np.sinh(s)[:, None]
        xd = OMEGA * (a * np.sinh(s)[:, None] + b * np.cosh(s)[:, None])
        return x, xd

    knots = np.linspace(0.0, HORIZON, int(round(HORIZON / h)) + 1)
    ends_x, ends_v = exact(np.array([0.0, HORIZON]))
    sol = lipm_collocation(knots, p, ends_x[0], ends_v[0], ends_x[1], ends_v[1])
    ts = np.linspace(0.0, HORIZON, 4801)
    x, xd = exact(ts)
    got = sol.trunk_state(ts)
    return np.abs(got.pos - x).max(), np.abs(got.vel - xd).max()


def lipm_piecewise_error(h):
    breaks = np.array([0.0, 0.4, 1.2, 2.0, HORIZON])
    p_break = np.array([[0.0, 0.0], [0.1, 0.06], [0.35, -0.06], [0.5, 0.05], [0.7, 0.0]])
    e0, e_end = np.array([0.02, -0.01]), np.array([-0.03, 0.015])
    ts = np.linspace(0.0, HORIZON, 4801)
    x = np.empty((ts.size, 2))
    xd = np.empty((ts.size, 2))
    x_end = np.empty((2, 2))
    xd_end = np.empty((2, 2))
    for j in range(2):
        x[:, j], xd[:, j], x_end[:, j], xd_end[:, j] = lipm_piecewise_linear(
            ts, breaks, p_break[:, j], OMEGA, e0[j], e_end[j]
        )
    knots = np.linspace(0.0, HORIZON, int(round(HORIZON / h)) + 1)
    cop_xy = np.stack([np.interp(knots, breaks, p_break[:, j]) for j in range(2)], axis=1)
    sol = lipm_collocation(knots, cop_xy, x_end[0], xd_end[0], x_end[1], xd_end[1])
    got = sol.trunk_state(ts)
    return np.abs(got.pos - x).max(), np.abs(got.vel - xd).max()


@pytest.mark.parametrize("error_fn", [lipm_constant_error, lipm_piecewise_error])
def test_lipm_matches_closed_form_with_second_order_convergence(error_fn):
    pos20, vel20 = error_fn(0.02)
    pos10, _ = error_fn(0.01)
    pos05, _ = error_fn(0.005)
    assert pos20 < 1e-3  # [m] with 20 ms knots
    assert vel20 < 1e-3  # [m/s]
    # O(h^2): halving h divides the error by about 4.
    assert 3.0 < pos20 / pos10 < 5.0
    assert 3.0 < pos10 / pos05 < 5.0


def test_lipm_analytic_helper_is_consistent():
    # Guard for the reference itself: x'' = omega^2 (x - p) by finite differences.
    breaks = np.array([0.0, 0.5, 1.0])
    p_break = np.array([0.0, 0.2, 0.25])
    ts = np.linspace(0.01, 0.99, 99)
    eps = 1e-4
    x, xd, _, _ = lipm_piecewise_linear(ts, breaks, p_break, OMEGA, 0.01, -0.02)
    xp, _, _, _ = lipm_piecewise_linear(ts + eps, breaks, p_break, OMEGA, 0.01, -0.02)
    xm, _, _, _ = lipm_piecewise_linear(ts - eps, breaks, p_break, OMEGA, 0.01, -0.02)
    away = np.abs(ts - 0.5) > 2 * eps
    xdd = (xp - 2 * x + xm) / eps**2
    p = np.interp(ts, breaks, p_break)
    np.testing.assert_allclose(xdd[away], OMEGA**2 * (x - p)[away], atol=1e-5)
    np.testing.assert_allclose(xd, (xp - xm) / (2 * eps), atol=1e-6)


# ---------------------------------------------------------------------------------------------
# Three-mass model
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(3))
def test_three_mass_zmp_equals_reference_cop_at_sites(seed):
    rng = np.random.default_rng(seed)
    knots = random_knots(rng, 125)  # about 2.5 s, non-uniform
    inputs = walking_inputs(rng, knots)
    sol = solve_walking(MODEL, knots, *inputs)
    zmp = multibody_zmp(MODEL, sol)
    cop = inputs[0]
    np.testing.assert_allclose(zmp[1:-1], cop[1:-1, :2], rtol=0, atol=1e-8)

    # The CoM starts and ends above the CoP and ends at rest.
    com = sol.com(knots[[0, -1]])
    np.testing.assert_allclose(com.pos, cop[[0, -1], :2], atol=1e-10)
    np.testing.assert_allclose(com.vel[1], 0.0, atol=1e-10)

    # The point-mass model on the same plan misses the multibody ZMP by far more: the test
    # above would catch a solver that ignored the legs.
    point = solve_walking(MODEL.point_mass(), knots, *inputs)
    point_as_three = dataclasses.replace(sol, trunk=_trunk_of(point, sol))
    err_point = np.abs(multibody_zmp(MODEL, point_as_three)[1:-1] - cop[1:-1, :2]).max()
    assert err_point > 1e-3  # [m]


def _trunk_of(point_solution, three_solution):
    """Trunk spline that gives the point-mass solution's CoM with the three-mass legs."""
    knots = point_solution.knots
    com = point_solution.trunk  # point mass: trunk == CoM
    legs = three_solution.leg_pos[:, :, :2]
    legs_acc = three_solution.leg_acc[:, :, :2]
    pos = trunk_from_com(MODEL, com.knot_values(), legs)
    acc = trunk_from_com(MODEL, com.knot_second_derivatives(), legs_acc)
    return KnotSpline(knots, pos, acc)


def test_three_mass_reduces_to_single_mass_for_massless_legs():
    rng = np.random.default_rng(11)
    knots = random_knots(rng, 100)
    cop, z_c, zdd_c, leg_pos, leg_acc = walking_inputs(rng, knots)
    m = 60.0
    model = ThreeMassModel(m_trunk=m, m_leg=0.0)
    bc = rng.uniform(-0.1, 0.1, size=(4, 2))
    kwargs = dict(start_pos=bc[0], start_vel=bc[1], end_pos=bc[2], end_vel=bc[3])
    sol = solve_three_mass(model, knots, cop, z_c, zdd_c, leg_pos, leg_acc, **kwargs)

    # Same as the point-mass ODE solved directly ...
    alpha = m * (z_c - cop[:, 2])
    gamma = -m * (zdd_c + GRAVITY)
    ref = solve_collocation(knots, alpha, gamma, gamma[:, None] * cop[:, :2], *bc)
    np.testing.assert_allclose(sol.trunk.knot_values(), ref.knot_values(), atol=1e-12)
    np.testing.assert_allclose(
        sol.trunk.knot_second_derivatives(), ref.knot_second_derivatives(), atol=1e-9
    )
    # ... independent of how the (massless) legs move, and the CoM is the trunk.
    other = solve_three_mass(model, knots, cop, z_c, zdd_c, 2 * leg_pos + 1, -leg_acc, **kwargs)
    np.testing.assert_allclose(other.trunk.knot_values(), sol.trunk.knot_values(), atol=1e-12)
    np.testing.assert_allclose(sol.trunk_height, z_c, atol=1e-12)
    ts = np.linspace(knots[0], knots[-1], 301)
    for a, b in zip(sol.com(ts), sol.trunk_state(ts), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
    # point_mass() keeps the total mass and moves it into the trunk.
    assert MODEL.point_mass().total_mass == pytest.approx(MODEL.total_mass)
    assert MODEL.point_mass().m_leg == 0.0


def test_com_uses_given_leg_states_and_interpolates_otherwise():
    rng = np.random.default_rng(5)
    knots = random_knots(rng, 90)
    inputs = walking_inputs(rng, knots)
    sol = solve_walking(MODEL, knots, *inputs)
    leg_pos, leg_acc = inputs[3], inputs[4]
    # At the knots the interpolant reproduces the given leg positions and accelerations.
    com = sol.com(knots)
    trunk = sol.trunk_state(knots)
    m_t, m_l, m = MODEL.m_trunk, MODEL.m_leg, MODEL.total_mass
    np.testing.assert_allclose(
        com.pos, (m_t * trunk.pos + m_l * leg_pos[:, :, :2].sum(axis=1)) / m, atol=1e-12
    )
    np.testing.assert_allclose(
        com.acc, (m_t * trunk.acc + m_l * leg_acc[:, :, :2].sum(axis=1)) / m, atol=1e-9
    )
    # Explicit leg states are used as given (shape t.shape + (2, 3)).
    ts = np.linspace(knots[0], knots[-1], 7)
    legs = rng.standard_normal((7, 2, 3))
    explicit = sol.com(ts, leg_pos=legs, leg_vel=legs, leg_acc=legs)
    trunk = sol.trunk_state(ts)
    for k in range(3):
        expected = (m_t * trunk[k] + m_l * legs[:, :, :2].sum(axis=1)) / m
        np.testing.assert_allclose(explicit[k], expected, atol=1e-12)
    with pytest.raises(ValueError, match="leg state must have shape"):
        sol.com(ts, leg_pos=legs[:3])


def test_natural_end_state_puts_com_over_cop_at_rest():
    rng = np.random.default_rng(2)
    legs = rng.standard_normal((2, 3))
    leg_vel = rng.standard_normal((2, 3))
    cop_end = np.array([0.8, 0.02, 0.1])
    pos, vel = natural_end_state(MODEL, cop_end, legs, leg_vel)
    m = MODEL.total_mass
    com = (MODEL.m_trunk * pos + MODEL.m_leg * legs[:, :2].sum(axis=0)) / m
    com_vel = (MODEL.m_trunk * vel + MODEL.m_leg * leg_vel[:, :2].sum(axis=0)) / m
    np.testing.assert_allclose(com, cop_end[:2], atol=1e-12)
    np.testing.assert_allclose(com_vel, 0.0, atol=1e-12)
    _, vel_rest = natural_end_state(MODEL, cop_end, legs)
    np.testing.assert_array_equal(vel_rest, np.zeros(2))


def test_trunk_below_cop_plane_raises():
    rng = np.random.default_rng(0)
    knots = np.linspace(0.0, 1.0, 51)
    cop, z_c, zdd_c, leg_pos, leg_acc = walking_inputs(rng, knots)
    cop[:, 2] = 1.5  # above the trunk
    with pytest.raises(ValueError, match="not above the CoP height"):
        solve_walking(MODEL, knots, cop, z_c, zdd_c, leg_pos, leg_acc)


def test_model_validation():
    with pytest.raises(ValueError, match="m_trunk"):
        ThreeMassModel(m_trunk=0.0, m_leg=1.0)
    with pytest.raises(ValueError, match="m_leg"):
        ThreeMassModel(m_trunk=10.0, m_leg=-1.0)


# ---------------------------------------------------------------------------------------------
# ZMP of point masses
# ---------------------------------------------------------------------------------------------


def test_zmp_of_point_masses():
    rng = np.random.default_rng(4)
    # A single mass at rest: the ZMP is below it, whatever the plane height.
    pos = rng.standard_normal((5, 1, 3))
    zmp = zmp_of_point_masses(pos, np.zeros_like(pos), np.array([3.0]), -1.0)
    np.testing.assert_allclose(zmp, pos[:, 0, :2], atol=1e-14)
    # General case: the moment about the ZMP vanishes (definition).
    pos = rng.standard_normal((6, 3, 3))
    acc = rng.standard_normal((6, 3, 3))
    masses = rng.uniform(1.0, 10.0, size=3)
    p_z = rng.standard_normal(6)
    zmp = zmp_of_point_masses(pos, acc, masses, p_z)
    moment = (
        masses[:, None]
        * (
            (pos[:, :, 2:] - p_z[:, None, None]) * acc[:, :, :2]
            - (pos[:, :, :2] - zmp[:, None, :]) * (acc[:, :, 2:] + GRAVITY)
        )
    ).sum(axis=1)
    np.testing.assert_allclose(moment, 0.0, atol=1e-10)
    with pytest.raises(ValueError, match="masses must have shape"):
        zmp_of_point_masses(pos, acc, masses[:2], 0.0)
