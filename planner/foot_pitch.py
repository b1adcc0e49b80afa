"""The feet's pitch in the walking pattern: the toe-off before lift-off and the swing pitch.

Toe-off: in the double support before a swing with a toe-off angle theta_off, the lifting
(rear) foot turns toe down about its toe joint's axis while the toe segment stays on the
ground, so the heel rises: from :data:`TOE_OFF_START` of the double support on, the angle
follows theta_off * s(u) with the cubic smoothstep s (zero rate at both ends). The toe joint
turns by the same angle the other way, which keeps the toe segment level.

Geometry (sole frame x forward, z up; the toe axis at (F, U) = (TOE_AXIS_FORWARD_M,
TOE_AXIS_UP_M) from the robot model): turning the foot by theta toe down (about +y) about
the axis moves the sole frame's origin to

    o(theta) = (F - F cos theta - U sin theta,  U + F sin theta - U cos theta),

so the heel rises by about F theta.

Swing pitch: the swing foot's pitch is a spline on the swing's own time grid (the same
smoothest cubic spline as its position, `planner.swing_spline`) from the toe-off angle at
lift-off to level at touch-down, through the control values

    c_j = max(pitch * PITCH_FACTORS[j], theta_off * max(0, 1 - tau_j / TOE_RETURN_PHASE)),

i.e. toe down by the pitch amplitude early in the swing, where a trailing foot passes the
obstacle's near edge, and level from the last control point on. The toe joint returns from
the toe-off angle to zero over the first TOE_RETURN_PHASE of the swing (smoothstep).
"""

from __future__ import annotations

import numpy as np

from planner.swing_parameters import PITCH_FACTORS
from robot.model import TOE_AXIS_FORWARD_M, TOE_AXIS_UP_M

#: Share of the double support after which the heel starts to rise. Early: after a long
#: step (the lead step of a step-over) the rear ankle is near its range already when the
#: double support begins (0.3 left the trailing step of a 0.15 m bar, 0.65 m behind its lead
#: step, with that ankle clamped and a task error).
TOE_OFF_START = 0.15
#: Swing phase by which the toe joint is back at zero and the toe-off's pitch decays.
TOE_RETURN_PHASE = 0.5


def smoothstep(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """s(u) = 3u^2 - 2u^3 on u clipped to [0, 1] and ds/du (arrays like u)."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u)


def toe_off_offset_m(theta_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The sole origin's displacement (forward, up) [m] in the foot's level sole frame when
    the foot is turned toe down by theta (n,) about the toe axis, and its derivative by
    theta [m/rad]: two (n, 2) arrays."""
    th = np.asarray(theta_rad, float)
    c, s = np.cos(th), np.sin(th)
    f, u = TOE_AXIS_FORWARD_M, TOE_AXIS_UP_M
    off = np.stack([f - f * c - u * s, u + f * s - u * c], axis=-1)
    d_off = np.stack([f * s - u * c, f * c + u * s], axis=-1)
    return off, d_off


def toe_off_angle(
    t_s: np.ndarray, t0_s: float, t1_s: float, angle_rad: float
) -> tuple[np.ndarray, np.ndarray]:
    """The toe-off angle [rad] and its rate [rad/s] at t (n,) in the double support
    [t0, t1] before a lift-off with toe-off `angle_rad`."""
    start = t0_s + TOE_OFF_START * (t1_s - t0_s)
    span = max(t1_s - start, 1e-9)
    s, ds = smoothstep((np.asarray(t_s, float) - start) / span)
    return angle_rad * s, angle_rad * ds / span


def swing_pitch_values(pitch_rad: float, toe_off_rad: float, control_fractions) -> np.ndarray:
    """The swing pitch spline's inputs (5,): lift-off, touch-down, the three control values."""
    tau = np.asarray(control_fractions, float)
    decay = toe_off_rad * np.maximum(0.0, 1.0 - tau / TOE_RETURN_PHASE)
    control = np.maximum(pitch_rad * np.asarray(PITCH_FACTORS), decay)
    return np.concatenate([[toe_off_rad, 0.0], control])


def swing_toe_angle(
    phase: np.ndarray, swing_s: float, toe_off_rad: float
) -> tuple[np.ndarray, np.ndarray]:
    """The toe joint's angle [rad] and rate [rad/s] in the swing at phases (n,) in [0, 1]."""
    s, ds = smoothstep(np.asarray(phase, float) / TOE_RETURN_PHASE)
    return toe_off_rad * (1.0 - s), -toe_off_rad * ds / (TOE_RETURN_PHASE * swing_s)
