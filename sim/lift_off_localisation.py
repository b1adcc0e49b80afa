"""Localisation at lift-off: the rest of the step moved onto where the stance foot settled.

At touch-down (`sim.step_execution.touch_down`) the plan and the ideal model are moved onto
where the landed foot is. That foot may still move: it lands a little short of the ideal
one (the real feet are closer together than the ideal model's), and in the double support
that follows the servos restore the ideal joint angles by pushing the feet apart; the less
loaded landed foot slides. After a 0.64 m step over a 0.13 m bar it slid on by 2.5 cm, so
the trailing swing ran 3 cm nearer the bar than its prediction and its toe touched it.

So once more at the first single-support tick, when the stance foot carries the robot and
stands still, if it stands flat (`stands_flat`; else the step keeps its touch-down
anchor): the planar rigid motion T (yaw, then translation) that takes the stance foot's
reference onto the real stance sole is applied to the ideal model
(`WholeBodyController.re_anchor`) and to the rest of the step's references: CoM, CoP,
torso yaw and the stance foot. The swing foot's reference is the path the prediction
checked against the obstacles, in the world: it starts moved by T (where the foot really
lifts off) and blends back to its world path over the first :data:`BLEND_PHASE` of the
swing (smoothstep), so it crosses the obstacle and lands where it was planned. The step's
end state, which the next step is planned from, gets the same T on CoM, support point and
stance foot (`shift_end_state`).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from planner.walking_pattern import PatternState, TaskSamples, transform_state

#: The stance sole counts as standing flat (a pose to localise on) within these [m], [rad]:
#: measured flat stances were within 0.5 mm; a foot still rolling onto its sole or tilted
#: by the stabiliser is no anchor (on walk_around_block one 4.6 mm up read as 2.2 cm off).
FLAT_HEIGHT_M = 0.002
FLAT_TILT_RAD = math.radians(1.0)
#: Fraction of the swing over which the swing foot's reference returns to its world path.
#: The foot is then still near its lift-off point, behind the obstacle it steps over.
BLEND_PHASE = 0.25
FEET = ("left", "right")  # index = TaskSamples' foot axis


class LiftOffShift(NamedTuple):
    """The rigid motion p -> Rz(yaw_rad) p + t_xy_m applied at a lift-off."""

    stance_foot: str
    yaw_rad: float
    t_xy_m: np.ndarray  # (2,)
    stance_offset_m: float = 0.0  # how far the real stance sole was from its reference [m]


def anchor_motion(ideal_xy, ideal_yaw_rad: float, sole_xpos, sole_xmat) -> tuple[float, np.ndarray]:
    """(yaw [rad], t (2,) [m]) of the planar rigid motion p -> Rz(yaw) p + t that takes an
    ideal foot pose onto a real sole (its site's world position (3,), rotation matrix (9,)):
    the localisation at touch-down and at lift-off."""
    real_yaw = math.atan2(sole_xmat[3], sole_xmat[0])
    dyaw = math.remainder(real_yaw - ideal_yaw_rad, 2 * math.pi)
    c, s = math.cos(dyaw), math.sin(dyaw)
    t = np.array(
        [
            sole_xpos[0] - (c * ideal_xy[0] - s * ideal_xy[1]),
            sole_xpos[1] - (s * ideal_xy[0] + c * ideal_xy[1]),
        ]
    )
    return dyaw, t


def lift_off_index(samples: TaskSamples) -> int | None:
    """The first single-support sample of a step's ticks, or None (no swing)."""
    swing = np.flatnonzero(samples.swing_foot >= 0)
    return int(swing[0]) if swing.size else None


def stands_flat(sole_xpos, sole_xmat, surface_z_m: float = 0.0) -> bool:
    """Whether a sole (its site's world position (3,), rotation matrix (9,)) stands flat on
    the surface `surface_z_m` [m] high that its foothold is on (the floor's 0, or a
    walkable top's; :data:`FLAT_HEIGHT_M`, :data:`FLAT_TILT_RAD`)."""
    return abs(float(sole_xpos[2]) - surface_z_m) <= FLAT_HEIGHT_M and float(
        sole_xmat[8]
    ) >= math.cos(FLAT_TILT_RAD)


def measure_shift(samples: TaskSamples, i: int, sole_xpos, sole_xmat) -> LiftOffShift:
    """T taking the stance foot's reference at sample i onto the real stance sole (its
    site's world position (3,) and rotation matrix (9,))."""
    stance = 1 - int(samples.swing_foot[i])
    ref_xy = samples.foot_pos_m[i, stance, :2]
    dyaw, t = anchor_motion(ref_xy, float(samples.foot_yaw_rad[i, stance]), sole_xpos, sole_xmat)
    offset = math.hypot(sole_xpos[0] - ref_xy[0], sole_xpos[1] - ref_xy[1])
    return LiftOffShift(FEET[stance], dyaw, t, offset)


def shift_samples(samples: TaskSamples, i: int, shift: LiftOffShift) -> None:
    """Move the references of samples i.. in place (module docstring)."""
    c, s = math.cos(shift.yaw_rad), math.sin(shift.yaw_rad)
    R = np.array([[c, -s], [s, c]])
    t = shift.t_xy_m
    k = FEET.index(shift.stance_foot)
    sw = 1 - k
    sl = slice(i, None)

    def move(p):  # (m, 2) positions in place
        p[:] = p @ R.T + t

    def turn(v):  # (m, 2) velocities in place
        v[:] = v @ R.T

    move(samples.com_pos_m[sl, :2])
    turn(samples.com_vel_mps[sl, :2])
    turn(samples.com_acc_mps2[sl, :2])
    move(samples.cop_m[sl])
    samples.torso_yaw_rad[sl] += shift.yaw_rad
    move(samples.foot_pos_m[sl, k, :2])
    turn(samples.foot_vel_mps[sl, k, :2])
    samples.foot_yaw_rad[sl, k] += shift.yaw_rad
    # the swing foot: moved by T at lift-off, back on its world path from BLEND_PHASE on
    x = np.clip(samples.swing_phase[sl] / BLEND_PHASE, 0.0, 1.0)
    w = 1.0 - x * x * (3.0 - 2.0 * x)  # (m,)
    rate = np.where(x < 1.0, 1.0 / (BLEND_PHASE * samples.swing_duration_s[sl]), 0.0)
    w_dot = -6.0 * x * (1.0 - x) * rate
    p = samples.foot_pos_m[sl, sw, :2]
    v = samples.foot_vel_mps[sl, sw, :2]
    d = p @ R.T + t - p  # (m, 2) what T does to the world path
    dv = v @ R.T - v
    v += w[:, None] * dv + w_dot[:, None] * d
    p += w[:, None] * d
    samples.foot_yaw_rad[sl, sw] += w * shift.yaw_rad
    samples.foot_yaw_rate_radps[sl, sw] += w_dot * shift.yaw_rad


def shift_end_state(state: PatternState, shift: LiftOffShift | None) -> PatternState:
    """The step's end state with T on the CoM, the support point and the stance foot (the
    landed foot is where it was planned)."""
    if shift is None:
        return state
    moved = transform_state(state, shift.yaw_rad, shift.t_xy_m)
    landed = next(foot for foot in state.feet if foot != shift.stance_foot)
    feet = dict(moved.feet)
    feet[landed] = state.feet[landed]
    return replace(moved, feet=feet)


__all__ = [
    "BLEND_PHASE",
    "LiftOffShift",
    "anchor_motion",
    "lift_off_index",
    "measure_shift",
    "stands_flat",
    "shift_end_state",
    "shift_samples",
]
