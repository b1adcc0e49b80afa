"""Localisation at lift-off (sim/lift_off_localisation.py): what moves, what stays in the
world, the blended swing's velocity against finite differences, and the option in an
episode."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.footstep_plan import Foothold
from planner.walking_pattern import PatternState, TaskSamples
from sim.lift_off_localisation import (
    BLEND_PHASE,
    LiftOffShift,
    lift_off_index,
    measure_shift,
    shift_end_state,
    shift_samples,
)

N, SWING_S = 400, 0.8


def _samples() -> TaskSamples:
    """A left swing (phase 0 -> 1 over SWING_S) with smooth world references, right stance."""
    t = np.linspace(0.0, SWING_S, N)
    phase = t / SWING_S
    foot = np.zeros((N, 2, 3))
    foot_vel = np.zeros((N, 2, 3))
    foot[:, 0, 0] = 0.6 * phase - 0.3 + 0.05 * np.sin(3 * t)  # the swing, forward
    foot_vel[:, 0, 0] = 0.6 / SWING_S + 0.15 * np.cos(3 * t)
    foot[:, 0, 1] = 0.1 + 0.02 * np.sin(2 * t)
    foot_vel[:, 0, 1] = 0.04 * np.cos(2 * t)
    foot[:, 1, :2] = (0.0, -0.1)  # the stance foot
    com = np.column_stack([0.1 * t, 0.01 * np.sin(4 * t), np.full(N, 0.88)])
    com_vel = np.column_stack([np.full(N, 0.1), 0.04 * np.cos(4 * t), np.zeros(N)])
    yaw = np.column_stack([0.2 * t, np.full(N, 0.05)])
    yaw_rate = np.column_stack([np.full(N, 0.2), np.zeros(N)])
    swing = np.zeros(N, dtype=int)
    swing[:20] = -1  # double support first
    return TaskSamples(
        t_s=t,
        com_pos_m=com,
        com_vel_mps=com_vel,
        com_acc_mps2=np.zeros((N, 3)),
        torso_yaw_rad=np.full(N, 0.05),
        torso_yaw_rate_radps=np.zeros(N),
        foot_pos_m=foot,
        foot_vel_mps=foot_vel,
        foot_yaw_rad=yaw,
        foot_yaw_rate_radps=yaw_rate,
        cop_m=com[:, :2].copy(),
        in_contact=np.ones((N, 2), dtype=bool),
        swing_foot=swing,
        swing_phase=np.where(swing >= 0, (t - t[20]) / (t[-1] - t[20]), 0.0),
        swing_duration_s=np.full(N, t[-1] - t[20]),
        foot_pitch_rad=np.zeros((N, 2)),
        foot_pitch_rate_radps=np.zeros((N, 2)),
        toe_rad=np.zeros((N, 2)),
        toe_rate_radps=np.zeros((N, 2)),
    )


def test_the_stance_side_moves_rigidly_and_the_swing_returns_to_its_world_path():
    s, before = _samples(), _samples()
    i = lift_off_index(s)
    assert i == 20
    shift = LiftOffShift("right", math.radians(2.0), np.array([0.025, -0.01]))
    shift_samples(s, i, shift)
    c, sn = math.cos(shift.yaw_rad), math.sin(shift.yaw_rad)
    R = np.array([[c, -sn], [sn, c]])
    moved = before.foot_pos_m[i:, 1, :2] @ R.T + shift.t_xy_m
    np.testing.assert_allclose(s.foot_pos_m[i:, 1, :2], moved, atol=1e-12)
    np.testing.assert_allclose(
        s.com_pos_m[i:, :2], before.com_pos_m[i:, :2] @ R.T + shift.t_xy_m, atol=1e-12
    )
    np.testing.assert_allclose(s.com_pos_m[:i], before.com_pos_m[:i])  # the past untouched
    # the swing: moved by T at lift-off, on its world path from BLEND_PHASE of the swing on
    swing_at_lift = before.foot_pos_m[i, 0, :2] @ R.T + shift.t_xy_m
    np.testing.assert_allclose(s.foot_pos_m[i, 0, :2], swing_at_lift, atol=1e-12)
    late = s.swing_phase >= BLEND_PHASE
    np.testing.assert_array_equal(s.foot_pos_m[late, 0], before.foot_pos_m[late, 0])
    np.testing.assert_array_equal(s.foot_pos_m[:, :, 2], before.foot_pos_m[:, :, 2])
    assert s.torso_yaw_rad[i] == pytest.approx(before.torso_yaw_rad[i] + shift.yaw_rad)


def test_the_blended_swing_velocity_matches_finite_differences():
    """The shifted swing's velocity and yaw rate (the blend's own rate included) against
    central differences of its position and yaw: 1e-4 m/s, 1e-4 rad/s on a 2 ms grid (the
    stencils across the blend's end left out: the smoothstep's acceleration jumps there)."""
    s = _samples()
    i = lift_off_index(s)
    shift_samples(s, i, LiftOffShift("right", math.radians(3.0), np.array([0.03, 0.02])))
    t = s.t_s
    j = np.arange(i + 1, N - 1)
    ph = s.swing_phase
    j = j[(ph[j - 1] >= BLEND_PHASE) | (ph[j + 1] < BLEND_PHASE)]
    assert j.size > N - i - 6
    fd = (s.foot_pos_m[j + 1, 0, :2] - s.foot_pos_m[j - 1, 0, :2]) / (t[j + 1] - t[j - 1])[:, None]
    np.testing.assert_allclose(s.foot_vel_mps[j, 0, :2], fd, atol=1e-4)
    fd_yaw = (s.foot_yaw_rad[j + 1, 0] - s.foot_yaw_rad[j - 1, 0]) / (t[j + 1] - t[j - 1])
    np.testing.assert_allclose(s.foot_yaw_rate_radps[j, 0], fd_yaw, atol=1e-4)


def test_the_measured_shift_takes_the_stance_reference_onto_the_real_sole():
    s = _samples()
    i = lift_off_index(s)
    yaw = 0.05 + 0.01
    xmat = np.array([math.cos(yaw), -math.sin(yaw), 0, math.sin(yaw), math.cos(yaw), 0, 0, 0, 1])
    shift = measure_shift(s, i, np.array([0.02, -0.11, 0.0]), xmat)
    assert shift.stance_foot == "right" and shift.yaw_rad == pytest.approx(0.01)
    c, sn = math.cos(shift.yaw_rad), math.sin(shift.yaw_rad)
    ref = s.foot_pos_m[i, 1, :2]
    np.testing.assert_allclose(
        [c * ref[0] - sn * ref[1], sn * ref[0] + c * ref[1]] + shift.t_xy_m, [0.02, -0.11]
    )


def test_the_end_state_moves_the_stance_side_but_not_the_landed_foot():
    feet = {
        "left": Foothold("left", 0.5, 0.1, 0.0, 0.0),
        "right": Foothold("right", 0.0, -0.1, 0.0, 0.0),
    }
    state = PatternState(1.0, np.array([0.25, 0.0, 0.88]), np.zeros(3), feet, (0.4, 0.1), False)
    out = shift_end_state(state, LiftOffShift("right", 0.0, np.array([0.02, 0.0])))
    assert out.feet["left"] == feet["left"]
    assert out.feet["right"].x == pytest.approx(0.02)
    assert out.com_pos_m[0] == pytest.approx(0.27) and out.support_point_m[0] == pytest.approx(0.42)
    assert shift_end_state(state, None) is state


@pytest.mark.episode
def test_the_option_is_what_moves_the_plan_at_lift_off(tmp_path, brief_flat_summary):
    """An episode with it records each step's lift-off shift and differs from one without."""
    out = {
        on: brief_flat_summary(tmp_path / str(on), lift_off_localisation=on) for on in (True, False)
    }
    with_shift = [st for st in out[True]["steps"] if "lift_off_shift_m" in st]
    assert len(with_shift) >= 2 and not any("lift_off_shift_m" in st for st in out[False]["steps"])
    assert max(st["lift_off_shift_m"] for st in with_shift) > 0.0
    m_on, m_off = out[True]["metrics"], out[False]["metrics"]
    assert m_on["foothold_error_m_mean"] != m_off["foothold_error_m_mean"]


def test_only_a_flat_standing_sole_is_an_anchor():
    flat = np.array([1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0])
    tilt = math.radians(2.0)
    tilted = np.array(
        [math.cos(tilt), 0, math.sin(tilt), 0, 1, 0, -math.sin(tilt), 0, math.cos(tilt)]
    )
    from sim.lift_off_localisation import stands_flat

    assert stands_flat(np.array([0.3, 0.1, -0.0004]), flat)
    assert not stands_flat(np.array([0.3, 0.1, 0.0046]), flat)
    assert not stands_flat(np.array([0.3, 0.1, 0.0]), tilted)
    # on a walkable top 0.14 m high: flat on it, not on the floor
    assert stands_flat(np.array([0.3, 0.1, 0.1396]), flat, 0.14)
    assert not stands_flat(np.array([0.3, 0.1, 0.1396]), flat)
    assert not stands_flat(np.array([0.3, 0.1, -0.0004]), flat, 0.14)
