"""Tests for planner.com_height: quintic blend, boundary values, continuity, Jacobian."""

import numpy as np
import pytest

from planner.com_height import CoMHeightProfile, quintic_blend

N_CASES = 200


def random_profiles(seed, n_cases=N_CASES):
    rng = np.random.default_rng(seed)
    for _ in range(n_cases):
        n_steps = int(rng.integers(1, 6))
        times = np.cumsum(np.concatenate([[rng.uniform(-1, 1)], rng.uniform(0.3, 1.5, n_steps)]))
        yield CoMHeightProfile(
            step_times_s=times,
            start_height_m=rng.uniform(0.8, 1.0),
            end_heights_m=rng.uniform(0.8, 1.0, n_steps),
            stance_sole_heights_m=rng.uniform(-0.2, 0.2, n_steps),
        )


def test_quintic_blend_closed_form():
    s = np.random.default_rng(0).uniform(0.0, 1.0, 1000)
    blend = quintic_blend(s)
    np.testing.assert_allclose(blend.value, 10 * s**3 - 15 * s**4 + 6 * s**5, atol=1e-14)
    np.testing.assert_allclose(blend.rate, 30 * s**2 - 60 * s**3 + 30 * s**4, atol=1e-12)
    np.testing.assert_allclose(blend.curvature, 60 * s - 180 * s**2 + 120 * s**3, atol=1e-12)
    ends = quintic_blend([0.0, 1.0])
    np.testing.assert_array_equal(ends.value, [0.0, 1.0])
    np.testing.assert_array_equal(ends.rate, [0.0, 0.0])
    np.testing.assert_array_equal(ends.curvature, [0.0, 0.0])


def test_profile_is_the_quintic_blend_in_each_step():
    for profile in random_profiles(seed=1, n_cases=50):
        knots = profile.knot_heights_m
        for k in range(profile.n_steps):
            t0, t1 = profile.step_times_s[k], profile.step_times_s[k + 1]
            s = np.linspace(0.0, 1.0, 17)[1:-1]
            z = profile.evaluate(t0 + s * (t1 - t0)).z_m
            expected = knots[k] + (knots[k + 1] - knots[k]) * (10 * s**3 - 15 * s**4 + 6 * s**5)
            np.testing.assert_allclose(z, expected, atol=1e-12)


def test_boundary_values_and_zero_derivatives():
    for profile in random_profiles(seed=2):
        state = profile.evaluate(profile.step_times_s)
        expected = np.concatenate(
            [[profile.start_height_m], profile.stance_sole_heights_m + profile.end_heights_m]
        )
        np.testing.assert_allclose(state.z_m, expected, atol=1e-12)
        np.testing.assert_allclose(state.zd_mps, 0.0, atol=1e-12)
        np.testing.assert_allclose(state.zdd_mps2, 0.0, atol=1e-12)


def test_continuity_up_to_acceleration_at_step_boundaries():
    delta = 1e-7
    for profile in random_profiles(seed=3):
        inner = profile.step_times_s[1:-1]
        if inner.size == 0:
            continue
        before, after = profile.evaluate(inner - delta), profile.evaluate(inner + delta)
        rise = np.max(np.abs(np.diff(profile.knot_heights_m))) + 1e-3
        duration = np.min(np.diff(profile.step_times_s))
        # Zero velocity and acceleration at the boundary: z jumps O(delta^3),
        # zd O(delta^2), zdd O(delta) across it.
        np.testing.assert_allclose(before.z_m, after.z_m, atol=1e-12)
        np.testing.assert_allclose(before.zd_mps, after.zd_mps, atol=1e-9)
        np.testing.assert_allclose(
            before.zdd_mps2, after.zdd_mps2, atol=240 * rise * delta / duration**3
        )


def test_derivatives_match_finite_differences():
    rng = np.random.default_rng(4)
    for profile in random_profiles(seed=4, n_cases=50):
        t = rng.uniform(profile.step_times_s[0], profile.step_times_s[-1], 20)
        step = 1e-6
        mid, plus, minus = (profile.evaluate(t + d) for d in (0.0, step, -step))
        np.testing.assert_allclose(mid.zd_mps, (plus.z_m - minus.z_m) / (2 * step), atol=1e-7)
        np.testing.assert_allclose(
            mid.zdd_mps2, (plus.zd_mps - minus.zd_mps) / (2 * step), atol=1e-6
        )


def test_height_jacobian_matches_finite_differences():
    rng = np.random.default_rng(5)
    for profile in random_profiles(seed=5):
        t = rng.uniform(profile.step_times_s[0] - 0.2, profile.step_times_s[-1] + 0.2, 25)
        jac = profile.height_jacobian(t)
        assert jac.dz_dheights.shape == (25, profile.n_steps)
        eps = 1e-4
        for k in range(profile.n_steps):
            heights_p = profile.end_heights_m.copy()
            heights_m = profile.end_heights_m.copy()
            heights_p[k] += eps
            heights_m[k] -= eps
            state_p = CoMHeightProfile(
                profile.step_times_s,
                profile.start_height_m,
                heights_p,
                profile.stance_sole_heights_m,
            ).evaluate(t)
            state_m = CoMHeightProfile(
                profile.step_times_s,
                profile.start_height_m,
                heights_m,
                profile.stance_sole_heights_m,
            ).evaluate(t)
            for analytic, sp, sm in zip(jac, state_p, state_m, strict=True):
                np.testing.assert_allclose(analytic[:, k], (sp - sm) / (2 * eps), atol=1e-8)


def test_times_outside_are_held_constant():
    profile = CoMHeightProfile([0.0, 1.0, 2.0], 0.9, [0.95, 0.85])
    state = profile.evaluate([-5.0, 5.0])
    np.testing.assert_allclose(state.z_m, [0.9, 0.85])
    np.testing.assert_array_equal(state.zd_mps, 0.0)
    np.testing.assert_array_equal(state.zdd_mps2, 0.0)


def test_invalid_profiles_raise():
    with pytest.raises(ValueError, match="increase strictly"):
        CoMHeightProfile([0.0, 1.0, 1.0], 0.9, [0.9, 0.9])
    with pytest.raises(ValueError, match="end_heights_m"):
        CoMHeightProfile([0.0, 1.0, 2.0], 0.9, [0.9])
    with pytest.raises(ValueError, match="stance_sole_heights_m"):
        CoMHeightProfile([0.0, 1.0], 0.9, [0.9], stance_sole_heights_m=[0.0, 0.1])
    with pytest.raises(ValueError, match="start_height_m"):
        CoMHeightProfile([0.0, 1.0], np.nan, [0.9])
    with pytest.raises(ValueError, match="t_s"):
        CoMHeightProfile([0.0, 1.0], 0.9, [0.9]).evaluate([np.nan])
