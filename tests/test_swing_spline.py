"""Tests for planner.swing_spline: boundary values, continuity, control points, optimality of
the fourth degree of freedom, derivatives, and agreement with independent constructions."""

import numpy as np
import pytest
from scipy.interpolate import PPoly
from scipy.linalg import null_space
from scipy.optimize import LinearConstraint, minimize

from planner.swing_spline import (
    DEFAULT_SWING_SPLINE,
    CubicSwingSpline,
    SwingFootTrajectory,
    swing_foot_state,
)

N_CASES = 250
SPLINE = DEFAULT_SWING_SPLINE


def random_cases(seed, n_cases=N_CASES, n_axes=3):
    """Yield (T [s], values (5, n_axes)) with values of scale up to ~1 m."""
    rng = np.random.default_rng(seed)
    for _ in range(n_cases):
        swing_time_s = rng.uniform(0.2, 2.0)
        scale = 10.0 ** rng.uniform(-2, 0)
        yield swing_time_s, scale * rng.normal(size=(5, n_axes))


def value_scale(swing_time_s, values):
    """A magnitude for position [m], velocity [m/s] and acceleration [m/s^2] tolerances."""
    base = np.max(np.abs(values))
    return base, base / swing_time_s, base / swing_time_s**2


def polynomial_rows(u, T):
    """Rows mapping local coefficients [a, b, c, d] to pos, vel, acc at unit time u."""
    return (
        np.array([u**3, u**2, u, 1.0]),
        np.array([3 * u**2, 2 * u, 1.0, 0.0]) / T,
        np.array([6 * u, 2.0, 0.0, 0.0]) / T**2,
    )


def test_default_timing_and_matrix_shape():
    assert SPLINE.n_segments == 7
    np.testing.assert_allclose(SPLINE.knot_fractions, np.arange(8) / 7)
    np.testing.assert_allclose(SPLINE.control_fractions, [0.25, 0.5, 0.75])
    assert SPLINE.coefficient_map.shape == (28, 5)
    # Boundary + continuity + control points = 6 + 18 + 3 = 27 conditions, one dof left.
    assert SPLINE.constraint_matrix.shape == (27, 28)
    assert np.linalg.matrix_rank(SPLINE.constraint_matrix) == 27
    assert not SPLINE.coefficient_map.flags.writeable


def test_boundary_values_and_zero_end_derivatives():
    for swing_time_s, values in random_cases(seed=0):
        pos_tol, vel_tol, acc_tol = (1e-9 * s for s in value_scale(swing_time_s, values))
        pos, vel, acc = SPLINE.evaluate(swing_time_s, values, [0.0, swing_time_s])
        np.testing.assert_allclose(pos[0], values[0], rtol=0, atol=pos_tol)
        np.testing.assert_allclose(pos[1], values[1], rtol=0, atol=pos_tol)
        np.testing.assert_allclose(vel, 0.0, rtol=0, atol=vel_tol)
        np.testing.assert_allclose(acc, 0.0, rtol=0, atol=acc_tol)


def test_times_outside_the_swing_are_clipped():
    swing_time_s, values = next(random_cases(seed=1, n_cases=1))
    inside = SPLINE.evaluate(swing_time_s, values, [0.0, swing_time_s])
    outside = SPLINE.evaluate(swing_time_s, values, [-1.0, 2.0 * swing_time_s])
    for a, b in zip(inside, outside, strict=True):
        np.testing.assert_array_equal(a, b)


def test_c2_continuity_at_interior_knots():
    h = np.diff(SPLINE.knot_fractions)
    for swing_time_s, values in random_cases(seed=2):
        tols = [1e-8 * s for s in value_scale(swing_time_s, values)]
        coef = SPLINE.coefficients(values)  # (N, 4, 3)
        for k in range(1, SPLINE.n_segments):
            left = polynomial_rows(h[k - 1], swing_time_s)
            right = polynomial_rows(0.0, swing_time_s)
            for row_left, row_right, tol in zip(left, right, tols, strict=True):
                np.testing.assert_allclose(
                    row_left @ coef[k - 1], row_right @ coef[k], rtol=0, atol=tol
                )


def test_curve_passes_through_control_points():
    for swing_time_s, values in random_cases(seed=3):
        t_c = SPLINE.control_fractions * swing_time_s
        pos = SPLINE.evaluate(swing_time_s, values, t_c).pos
        np.testing.assert_allclose(pos, values[2:], rtol=0, atol=1e-9 * np.max(np.abs(values)))


def test_fourth_dof_minimises_squared_acceleration():
    a_matrix, q_matrix = SPLINE.constraint_matrix, SPLINE.acc_gram_matrix
    direction = null_space(a_matrix)
    assert direction.shape == (28, 1)
    direction = direction[:, 0]
    for _, values in random_cases(seed=4, n_cases=N_CASES, n_axes=1):
        coef = SPLINE.coefficient_map @ values[:, 0]
        cost = coef @ q_matrix @ coef
        # Stationary along the only direction that keeps all conditions ...
        curvature = direction @ q_matrix @ direction
        assert abs(direction @ q_matrix @ coef) <= 1e-9 * np.sqrt(cost * curvature)
        # ... and every step along it raises the integral of acc^2.
        for eps in (-1.0, -1e-2, 1e-2, 1.0):
            perturbed = coef + eps * np.max(np.abs(values)) * direction
            np.testing.assert_allclose(
                a_matrix @ perturbed, SPLINE.constraint_rhs_map @ values[:, 0], atol=1e-9
            )
            assert perturbed @ q_matrix @ perturbed > cost
    # The same statement in real time, through the public integral.
    swing_time_s, values = next(random_cases(seed=5, n_cases=1))
    integral = SPLINE.acc_squared_integral(swing_time_s, values)
    t = np.linspace(0.0, swing_time_s, 20001)
    acc = SPLINE.evaluate(swing_time_s, values, t).acc
    np.testing.assert_allclose(integral, np.trapezoid(acc**2, t, axis=0), rtol=1e-6)


def test_velocity_and_acceleration_match_finite_differences():
    rng = np.random.default_rng(6)
    for swing_time_s, values in random_cases(seed=6):
        _, vel_scale, acc_scale = value_scale(swing_time_s, values)
        # Away from the knots, where the jerk jumps and central differences lose an order.
        tau = rng.uniform(0.01, 0.99, size=8)
        tau = tau[np.min(np.abs(tau[:, None] - SPLINE.knot_fractions), axis=1) > 1e-4]
        t = tau * swing_time_s
        step = 1e-6 * swing_time_s
        plus = SPLINE.evaluate(swing_time_s, values, t + step)
        minus = SPLINE.evaluate(swing_time_s, values, t - step)
        mid = SPLINE.evaluate(swing_time_s, values, t)
        np.testing.assert_allclose(
            mid.vel, (plus.pos - minus.pos) / (2 * step), rtol=0, atol=1e-5 * vel_scale
        )
        np.testing.assert_allclose(
            mid.acc, (plus.vel - minus.vel) / (2 * step), rtol=0, atol=1e-5 * acc_scale
        )


def test_basis_matrices_reproduce_evaluate():
    swing_time_s, values = next(random_cases(seed=7, n_cases=1))
    t = np.linspace(0.0, swing_time_s, 57)
    basis = SPLINE.basis(swing_time_s, t)
    sample = SPLINE.evaluate(swing_time_s, values, t)
    assert basis.pos_basis.shape == (57, 5)
    for b, x in zip(basis, sample, strict=True):
        np.testing.assert_allclose(b @ values, x, rtol=0, atol=1e-12)
    # One-dimensional values give one-dimensional samples.
    np.testing.assert_allclose(SPLINE.evaluate(swing_time_s, values[:, 0], t).pos, sample.pos[:, 0])


def test_evaluation_agrees_with_scipy_ppoly():
    """scipy's piecewise-polynomial evaluator on the same coefficients (in seconds)."""
    knots = SPLINE.knot_fractions
    for swing_time_s, values in random_cases(seed=8, n_cases=20):
        coef = SPLINE.coefficients(values)  # (N, 4, 3), local unit time
        # Local time in seconds: u = (t - t_k) / T, so a u^3 -> (a / T^3) (t - t_k)^3 ...
        powers = swing_time_s ** -np.arange(3, -1, -1.0)
        ppoly = PPoly(np.moveaxis(coef * powers[None, :, None], 1, 0), knots * swing_time_s)
        t = np.linspace(0.0, swing_time_s, 101)
        sample = SPLINE.evaluate(swing_time_s, values, t)
        scales = value_scale(swing_time_s, values)
        for order, (x, scale) in enumerate(zip(sample, scales, strict=True)):
            np.testing.assert_allclose(x, ppoly(t, nu=order), rtol=0, atol=1e-9 * scale)


def reference_global_coefficients(swing_time_s, values_1d, knot_fractions, control_fractions):
    """Independent construction in the paper's form c_k(t) = a t^3 + b t^2 + c t + d with
    global time t [s]: dense conditions, then the nullspace method for min int acc^2 dt."""
    knots = np.asarray(knot_fractions) * swing_time_s
    n_seg = knots.size - 1
    rows, rhs = [], []

    def deriv_row(seg, t, order):
        row = np.zeros(4 * n_seg)
        if order == 0:
            row[4 * seg : 4 * seg + 4] = [t**3, t**2, t, 1]
        elif order == 1:
            row[4 * seg : 4 * seg + 4] = [3 * t**2, 2 * t, 1, 0]
        else:
            row[4 * seg : 4 * seg + 4] = [6 * t, 2, 0, 0]
        return row

    for order in range(3):
        rows.append(deriv_row(0, knots[0], order))
        rhs.append(values_1d[0] if order == 0 else 0.0)
        rows.append(deriv_row(n_seg - 1, knots[-1], order))
        rhs.append(values_1d[1] if order == 0 else 0.0)
    for k in range(1, n_seg):
        for order in range(3):
            rows.append(deriv_row(k - 1, knots[k], order) - deriv_row(k, knots[k], order))
            rhs.append(0.0)
    for j, tau in enumerate(control_fractions):
        t = tau * swing_time_s
        seg = min(int(np.searchsorted(knots, t, side="right")) - 1, n_seg - 1)
        rows.append(deriv_row(seg, t, 0))
        rhs.append(values_1d[2 + j])
    a_matrix, b = np.array(rows), np.array(rhs)

    # int_{t0}^{t1} (6 a t + 2 b)^2 dt as a quadratic form, exactly.
    q_matrix = np.zeros((4 * n_seg, 4 * n_seg))
    for k in range(n_seg):
        t0, t1 = knots[k], knots[k + 1]

        def integral(p, t0=t0, t1=t1):
            return (t1**p - t0**p) / p

        q_matrix[4 * k : 4 * k + 2, 4 * k : 4 * k + 2] = [
            [36 * integral(3), 12 * integral(2)],
            [12 * integral(2), 4 * integral(1)],
        ]
    particular = np.linalg.lstsq(a_matrix, b, rcond=None)[0]
    basis = null_space(a_matrix)
    weights = -np.linalg.solve(basis.T @ q_matrix @ basis, basis.T @ q_matrix @ particular)
    return particular + basis @ weights, a_matrix, b, q_matrix


def local_to_global(coef_local, swing_time_s, knot_fractions):
    """Convert (N, 4) local unit-time coefficients to (N, 4) global-time [a, b, c, d]."""
    out = np.empty_like(coef_local)
    for k, row in enumerate(coef_local):
        local = np.polynomial.Polynomial(row[::-1])
        t_k = knot_fractions[k] * swing_time_s
        global_poly = local(np.polynomial.Polynomial([-t_k / swing_time_s, 1.0 / swing_time_s]))
        out[k] = np.pad(global_poly.coef, (0, 4 - global_poly.coef.size))[::-1]
    return out


@pytest.mark.parametrize(
    "knots, controls, n_cases",
    [
        (np.arange(8) / 7, (0.25, 0.5, 0.75), 200),
        ((0.0, 0.1, 0.25, 0.4, 0.6, 0.8, 0.9, 1.0), (0.2, 0.55, 0.85), 50),
        (np.arange(9) / 8, (0.3, 0.6), 50),
    ],
)
def test_coefficients_match_independent_dense_solve(knots, controls, n_cases):
    spline = CubicSwingSpline(knots, controls)
    n_values = 2 + len(controls)
    for swing_time_s, values in random_cases(seed=9, n_cases=n_cases, n_axes=1):
        values_1d = values[:n_values, 0]
        reference = reference_global_coefficients(swing_time_s, values_1d, knots, controls)[0]
        ours = local_to_global(spline.coefficients(values_1d), swing_time_s, spline.knot_fractions)
        scale = np.max(np.abs(reference))
        np.testing.assert_allclose(ours.ravel(), reference, rtol=0, atol=1e-8 * scale)


def test_coefficients_match_scipy_constrained_minimisation():
    knots, controls = SPLINE.knot_fractions, SPLINE.control_fractions
    rng = np.random.default_rng(10)
    for _ in range(5):
        swing_time_s = rng.uniform(0.5, 1.5)
        values_1d = rng.normal(size=5) * 0.1
        _, a_matrix, b, q_matrix = reference_global_coefficients(
            swing_time_s, values_1d, knots, controls
        )
        result = minimize(
            lambda x, q=q_matrix: x @ q @ x,
            np.zeros(a_matrix.shape[1]),
            jac=lambda x, q=q_matrix: 2 * q @ x,
            hess=lambda x, q=q_matrix: 2 * q,
            constraints=[LinearConstraint(a_matrix, b, b)],
            method="trust-constr",
            options={"gtol": 1e-12, "xtol": 1e-14, "maxiter": 5000},
        )
        assert result.status in (1, 2), result.message
        ours = local_to_global(SPLINE.coefficients(values_1d), swing_time_s, knots).ravel()
        np.testing.assert_allclose(ours, result.x, rtol=0, atol=1e-8 * np.max(np.abs(ours)))


def test_invalid_timing_and_inputs_raise():
    with pytest.raises(ValueError, match="knot_fractions"):
        CubicSwingSpline(knot_fractions=(0.0, 0.5, 0.4, 1.0))
    with pytest.raises(ValueError, match="knot_fractions"):
        CubicSwingSpline(knot_fractions=(0.1, 0.5, 1.0))
    with pytest.raises(ValueError, match="control_fractions"):
        CubicSwingSpline(control_fractions=(0.5, 0.25, 0.75))
    with pytest.raises(ValueError, match="control_fractions"):
        CubicSwingSpline(control_fractions=(0.0, 0.5))
    with pytest.raises(ValueError, match="segments"):
        CubicSwingSpline(knot_fractions=np.arange(6) / 5, control_fractions=(0.25, 0.5, 0.75))
    with pytest.raises(ValueError, match="swing duration"):
        SPLINE.evaluate(0.0, np.zeros(5), [0.0])
    with pytest.raises(ValueError, match="values must have shape"):
        SPLINE.evaluate(1.0, np.zeros((4, 3)), [0.0])
    with pytest.raises(ValueError, match="finite"):
        SPLINE.basis(1.0, [np.nan])


# --------------------------------------------------------------------- swing foot


def random_steps(seed, n_cases=N_CASES):
    """Yield (lift_off_pose, touch_down_pose, T_swing [s], dz [m], dy [m])."""
    rng = np.random.default_rng(seed)
    for _ in range(n_cases):
        p0 = np.concatenate([rng.uniform(-1, 1, 2), rng.uniform(-0.1, 0.1, 1)])
        step = np.concatenate([rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.15, 0.15, 1)])
        yaw0, yaw1 = rng.uniform(-np.pi, np.pi, 2)
        yield (
            np.append(p0, yaw0),
            np.append(p0 + step, yaw1),
            rng.uniform(0.3, 1.5),
            rng.uniform(0.0, 0.2, 3),
            rng.uniform(-0.1, 0.1, 3),
        )


def test_swing_foot_boundaries_and_control_points():
    tau_c = SPLINE.control_fractions
    for pose0, pose1, swing_time_s, dz, dy in random_steps(seed=11):
        t = np.concatenate([[0.0, swing_time_s], tau_c * swing_time_s])
        state = swing_foot_state(pose0, pose1, swing_time_s, dz, dy, t)
        np.testing.assert_allclose(state.pos_world_m[0], pose0[:3], atol=1e-9)
        np.testing.assert_allclose(state.pos_world_m[1], pose1[:3], atol=1e-9)
        for x in (state.vel_world_mps, state.acc_world_mps2):
            np.testing.assert_allclose(x[:2], 0.0, atol=1e-8)
        np.testing.assert_allclose(state.yaw_rate_radps[:2], 0.0, atol=1e-8)
        np.testing.assert_allclose(state.yaw_acc_radps2[:2], 0.0, atol=1e-8)
        assert state.yaw_rad[0] == pytest.approx(pose0[3], abs=1e-9)
        yaw_error = (state.yaw_rad[1] - pose1[3] + np.pi) % (2 * np.pi) - np.pi
        assert yaw_error == pytest.approx(0.0, abs=1e-9)
        assert abs(state.yaw_rad[1] - pose0[3]) <= np.pi + 1e-9  # short way round

        # Control points: line point + dz vertically + dy along the horizontal step direction.
        line = pose0[:3] + tau_c[:, None] * (pose1[:3] - pose0[:3])
        sagittal = np.append(pose1[:2] - pose0[:2], 0.0)
        sagittal /= np.linalg.norm(sagittal)
        lateral = np.cross([0.0, 0.0, 1.0], sagittal)
        offset = state.pos_world_m[2:] - line
        np.testing.assert_allclose(offset[:, 2], dz, atol=1e-9)
        np.testing.assert_allclose(offset @ sagittal, dy, atol=1e-9)
        np.testing.assert_allclose(offset @ lateral, 0.0, atol=1e-9)


def test_zero_offsets_follow_the_straight_line():
    for pose0, pose1, swing_time_s, _, _ in random_steps(seed=12, n_cases=50):
        t = np.linspace(0.0, swing_time_s, 40)
        pos = swing_foot_state(pose0, pose1, swing_time_s, np.zeros(3), np.zeros(3), t)[0]
        step = pose1[:3] - pose0[:3]
        np.testing.assert_allclose(np.cross(pos - pose0[:3], step), 0.0, atol=1e-9)


def test_offset_jacobians_match_finite_differences():
    rng = np.random.default_rng(13)
    for pose0, pose1, swing_time_s, dz, dy in random_steps(seed=13):
        t = rng.uniform(0.0, swing_time_s, size=15)
        trajectory = SwingFootTrajectory(pose0, pose1, swing_time_s, t)
        assert trajectory.dpos_doffsets.shape == (15, 3, 6)
        offsets = np.concatenate([dz, dy])
        eps = 1e-4
        for i in range(6):
            plus, minus = offsets.copy(), offsets.copy()
            plus[i] += eps
            minus[i] -= eps
            state_p = trajectory.evaluate(plus[:3], plus[3:])
            state_m = trajectory.evaluate(minus[:3], minus[3:])
            for jac, sp, sm in zip(
                (trajectory.dpos_doffsets, trajectory.dvel_doffsets, trajectory.dacc_doffsets),
                state_p[:3],
                state_m[:3],
                strict=True,
            ):
                fd = (sp - sm) / (2 * eps)
                np.testing.assert_allclose(
                    jac[:, :, i], fd, rtol=0, atol=1e-7 * (1 + np.abs(fd).max())
                )


def test_swing_foot_velocity_matches_finite_differences():
    for pose0, pose1, swing_time_s, dz, dy in random_steps(seed=14, n_cases=50):
        t = np.linspace(0.05, 0.95, 30) * swing_time_s
        step = 1e-6
        mid = swing_foot_state(pose0, pose1, swing_time_s, dz, dy, t)
        plus = swing_foot_state(pose0, pose1, swing_time_s, dz, dy, t + step)
        minus = swing_foot_state(pose0, pose1, swing_time_s, dz, dy, t - step)
        np.testing.assert_allclose(
            mid.vel_world_mps, (plus.pos_world_m - minus.pos_world_m) / (2 * step), atol=1e-6
        )
        np.testing.assert_allclose(
            mid.yaw_rate_radps, (plus.yaw_rad - minus.yaw_rad) / (2 * step), atol=1e-6
        )


def test_vertical_step_uses_touch_down_yaw_direction():
    yaw1 = 0.3
    pose0 = np.array([0.2, -0.1, 0.0, 0.0])
    pose1 = np.array([0.2, -0.1, 0.12, yaw1])
    dy = np.array([0.01, 0.02, 0.03])
    trajectory = SwingFootTrajectory(pose0, pose1, 0.8, SPLINE.control_fractions * 0.8)
    np.testing.assert_allclose(trajectory.sagittal_dir_world, [np.cos(yaw1), np.sin(yaw1), 0.0])
    pos = trajectory.evaluate(np.zeros(3), dy).pos_world_m
    line = trajectory.line_control_points_world_m
    np.testing.assert_allclose(pos - line, dy[:, None] * trajectory.sagittal_dir_world, atol=1e-12)


def test_yaw_turns_the_short_way_across_pi():
    pose0 = np.array([0.0, 0.0, 0.0, 3.0])
    pose1 = np.array([0.3, 0.0, 0.0, -3.0])
    t = np.linspace(0.0, 1.0, 101)
    yaw = swing_foot_state(pose0, pose1, 1.0, np.zeros(3), np.zeros(3), t).yaw_rad
    assert yaw[-1] == pytest.approx(2 * np.pi - 3.0)
    assert np.all(np.diff(yaw) >= -1e-12)  # monotone through pi


def test_swing_foot_rejects_bad_inputs():
    with pytest.raises(ValueError, match="lift_off_pose"):
        SwingFootTrajectory([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], 1.0, [0.0])
    trajectory = SwingFootTrajectory([0, 0, 0, 0], [0.3, 0, 0, 0], 1.0, [0.0, 0.5])
    with pytest.raises(ValueError, match="dz_m"):
        trajectory.evaluate(np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="3 control points"):
        SwingFootTrajectory(
            [0, 0, 0, 0],
            [0.3, 0, 0, 0],
            1.0,
            [0.0],
            spline=CubicSwingSpline(control_fractions=[0.5]),
        )
