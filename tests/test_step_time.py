"""Tests for planner.step_time: eq. (9) and the step length along the walking direction."""

import math

import numpy as np
import pytest

from planner.step_time import step_length_along, step_time_s

T_MIN_S, T_MAX_S = 0.6, 1.2


def test_below_minimum_uses_minimum():
    # 0.1 m at 0.5 m/s -> 0.2 s < T_min.
    assert step_time_s(0.1, 0.5, T_MIN_S, T_MAX_S) == T_MIN_S


def test_between_limits_uses_length_over_speed():
    assert step_time_s(0.4, 0.5, T_MIN_S, T_MAX_S) == pytest.approx(0.8)
    # The sign of the desired velocity does not matter (|v_des|).
    assert step_time_s(0.4, -0.5, T_MIN_S, T_MAX_S) == pytest.approx(0.8)


def test_above_maximum_uses_maximum():
    assert step_time_s(1.0, 0.5, T_MIN_S, T_MAX_S) == T_MAX_S
    assert step_time_s(1.0, 0.5, T_MIN_S, math.inf) == pytest.approx(2.0)


def test_boundaries_are_met_exactly():
    assert step_time_s(0.3, 0.5, T_MIN_S, T_MAX_S) == pytest.approx(T_MIN_S)
    assert step_time_s(0.6, 0.5, T_MIN_S, T_MAX_S) == pytest.approx(T_MAX_S)
    assert step_time_s(0.25, 0.5, 0.5, 0.5) == 0.5
    assert step_time_s(0.0, 0.5, T_MIN_S, T_MAX_S) == T_MIN_S


def test_is_continuous_and_monotone_in_step_length():
    lengths = np.linspace(0.0, 1.0, 201)
    times = np.array([step_time_s(dl, 0.5, T_MIN_S, T_MAX_S) for dl in lengths])
    assert np.all(np.diff(times) >= 0.0)
    assert np.max(np.abs(np.diff(times))) <= 0.005 / 0.5 + 1e-12
    assert times.min() == T_MIN_S and times.max() == T_MAX_S


@pytest.mark.parametrize(
    "args, match",
    [
        ((0.3, 0.0, T_MIN_S, T_MAX_S), "v_des_mps must be non-zero"),
        ((0.3, 0.5, 0.0, T_MAX_S), "t_min_s"),
        ((0.3, 0.5, -0.1, T_MAX_S), "t_min_s"),
        ((0.3, 0.5, 1.3, T_MAX_S), "t_min_s must be <= t_max_s"),
        ((math.nan, 0.5, T_MIN_S, T_MAX_S), "delta_l_m must not be NaN"),
        ((0.3, math.nan, T_MIN_S, T_MAX_S), "v_des_mps must not be NaN"),
        ((0.3, 0.5, math.nan, T_MAX_S), "t_min_s must not be NaN"),
        ((0.3, 0.5, T_MIN_S, math.nan), "t_max_s must not be NaN"),
        ((-0.3, 0.5, T_MIN_S, T_MAX_S), "delta_l_m"),
    ],
)
def test_invalid_inputs_raise(args, match):
    with pytest.raises(ValueError, match=match):
        step_time_s(*args)


def test_step_length_along_walking_direction():
    assert step_length_along([0.0, 0.0], [0.3, 0.2], 0.0) == pytest.approx(0.3)
    assert step_length_along([0.0, 0.0], [0.3, 0.2], math.pi / 2) == pytest.approx(0.2)
    # Absolute value of the projection: a backward step has a positive length.
    assert step_length_along([1.0, 1.0], [0.7, 1.2], 0.0) == pytest.approx(0.3)
    yaw = 0.7
    direction = np.array([math.cos(yaw), math.sin(yaw)])
    lateral = np.array([-direction[1], direction[0]])
    stance = np.array([0.4, -0.2])
    target = stance + 0.35 * direction + 0.1 * lateral
    assert step_length_along(stance, target, yaw) == pytest.approx(0.35)


def test_step_length_along_rejects_bad_inputs():
    with pytest.raises(ValueError, match="footholds"):
        step_length_along([0.0, 0.0, 0.0], [0.3, 0.2], 0.0)
    with pytest.raises(ValueError, match="finite"):
        step_length_along([0.0, np.nan], [0.3, 0.2], 0.0)
    with pytest.raises(ValueError, match="walking_dir_yaw_rad"):
        step_length_along([0.0, 0.0], [0.3, 0.2], math.inf)
