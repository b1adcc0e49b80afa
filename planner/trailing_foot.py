"""Toe-off and swing pitch of a step from the leg's kinematics.

A foot that lifts off far behind the stance foot, or that must rise high while still behind
the hip (the trailing foot of a step over an obstacle), needs more ankle dorsiflexion than
Lola's ankle has (about 44-49 degrees less the 5 degree margin) if it is held level. Lola,
like HRP-2 and Atlas, turns the foot toe down instead: the heel rises about the toe joint in
the double support before lift-off (toe-off), and the swing foot stays pitched toe down
while it passes the obstacle.

The angles follow from the planar leg (:func:`planner.step_over.leg_ik`: thigh and shank
from the robot model, hip at the walking height plus the step's H above the nominal):

* the hip is where the step's own pattern puts it: over the planned CoM, the walking
  posture's distance below it (the pattern is built once level, then again with the
  angles found here);
* toe-off: at lift-off, the ankle flexion that a level rear foot would need, less the
  usable ankle range (upper limit less margin less :data:`ANKLE_SLACK_RAD`), is the
  toe-off angle (zero when it fits; the foot turns about the toe axis, which also raises
  the heel). A pitched foot needs that much less ankle flexion; the toe joint turns the
  other way;
* swing pitch (raised swings only): along the swing the pitch each sample of the planned
  foot path needs is found the same way, and the amplitude is the largest need divided by
  the pitch profile's value there (`planner.foot_pitch`). The pitched toe tip hangs
  SOLE_FRONT sin(pitch) below the level sole: dz grows by that drop, but not above the
  highest swing the leg can follow (`planner.step_over.MAX_CLEARANCE_M`; higher, the knee
  runs out of range first).

Both are capped at :data:`MAX_FOOT_PITCH_RAD`; a step whose need exceeds the cap is left to
the prediction to judge (its verdict names the joint).
"""

from __future__ import annotations

import math

import numpy as np

from planner.foot_pitch import swing_pitch_values, toe_off_offset_m
from planner.pattern_inputs import StepParams
from planner.step_over import (
    JOINT_MARGIN_RAD,
    WALKING_HIP_HEIGHT_M,
    leg_ik,
    pitched_dz_m,
)
from planner.swing_parameters import (
    MAX_FOOT_PITCH_RAD,
    NOMINAL_COM_HEIGHT_M,
    SwingParameters,
)
from planner.swing_spline import DEFAULT_SWING_SPLINE
from planner.walking_pattern import StepPattern
from robot.model import (
    ANKLE_FLEXION_MAX_RAD,
    ANKLE_TO_SOLE_M,
    SHANK_M,
    THIGH_M,
)
from robot.model import SIDES as FEET

#: The design keeps the ankle this far inside its margined range [rad] (the CoM is not
#: exactly over the stance foot, the foot lags its reference).
ANKLE_SLACK_RAD = math.radians(6.0)
#: The swing is checked at these unit-swing times (where a trailing foot passes an
#: obstacle's near edge and is still behind the hip).
_TAU = np.linspace(0.05, 0.9, 18)


def _pitch_profile() -> np.ndarray:
    """The swing pitch per unit amplitude at the checked unit-swing times (n,)."""
    basis = DEFAULT_SWING_SPLINE.basis(1.0, _TAU).pos_basis
    return basis @ swing_pitch_values(1.0, 0.0, DEFAULT_SWING_SPLINE.control_fractions)


_PITCH = _pitch_profile()
#: The hip joints below the whole-body CoM in the walking posture [m].
HIP_BELOW_COM_M = NOMINAL_COM_HEIGHT_M - WALKING_HIP_HEIGHT_M
#: Samples whose pitch profile is at least this share of the amplitude set the amplitude.
PLATEAU = 0.9
#: A step that is not raised gets a toe-off only from this angle on [rad]: on ordinary
#: steps the rule asks 4-7 degrees, and those small heel lifts on every step made the
#: generated courses of `lola generate` fall (the stabiliser's ankle loop on a rear foot
#: that stands on its toe segment); a long step that needs more still gets it.
MIN_TOE_OFF_RAD = math.radians(10.0)
_ON_PLATEAU = _PITCH >= PLATEAU
#: Angles below this are not worth a toe-off or a pitch [rad].
MIN_ANGLE_RAD = math.radians(3.0)
_THETA = np.linspace(0.0, MAX_FOOT_PITCH_RAD, 45)
_TOE_OFF_FWD, _TOE_OFF_UP = toe_off_offset_m(_THETA)[0].T


def _needed_pitch(dx_m: float, height_m: float, hip_m: float, about_toe: bool = False) -> float:
    """Toe-down pitch [rad] that keeps a sole at `dx_m` ahead of the hip and `height_m` above
    the floor within the ankle's usable range (0 when a level foot fits; inf when no pitch
    up to the cap reaches or fits); `about_toe`: the foot turns about its toe axis (a toe-off: the
    sole frame's origin rises with the heel)."""
    usable = ANKLE_FLEXION_MAX_RAD - JOINT_MARGIN_RAD - ANKLE_SLACK_RAD
    for i, theta in enumerate(_THETA):
        sx, sz = dx_m, height_m
        if about_toe:
            sx, sz = sx + _TOE_OFF_FWD[i], sz + _TOE_OFF_UP[i]
        # the ankle above the pitched sole frame's origin
        ax = sx + ANKLE_TO_SOLE_M * math.sin(theta)
        az = sz + ANKLE_TO_SOLE_M * math.cos(theta)
        ik = leg_ik(ax, hip_m - az, THIGH_M, SHANK_M)
        if ik is None:  # out of reach level; a pitched foot brings the ankle nearer the hip
            continue
        if ik[2] - theta <= usable:  # (hip, knee, ankle of a level foot)
            return float(theta)
    return math.inf


def design_foot_pitch(pattern: StepPattern, step: StepParams) -> SwingParameters:
    """The swing of `step` (the first step of `pattern`, built with that step level and
    without toe-off) with the toe-off and swing pitch it needs (module docstring): the hip
    is taken over the pattern's CoM, :data:`HIP_BELOW_COM_M` below it, and the swing foot
    where the pattern has it."""
    swing = step.swing
    k = FEET.index(step.foothold.foot)
    yaw = step.foothold.yaw
    heading = np.array([math.cos(yaw), math.sin(yaw)])
    t_lift = pattern.t_swing_start_s
    # lift-off, and (raised swings only: the others keep a level foot) the swing's plateau
    tau = _TAU[_ON_PLATEAU] if swing.raised else _TAU[:0]
    t = np.concatenate([[t_lift], t_lift + tau * (pattern.t_end_s - t_lift)])
    smp = pattern.sample(t)
    dx = (smp.foot_pos_m[:, k, :2] - smp.com_pos_m[:, :2]) @ heading  # ahead of the hip
    hip_z = smp.com_pos_m[:, 2] - HIP_BELOW_COM_M
    toe_off = 0.0
    if dx[0] < 0.0:
        need = _needed_pitch(dx[0], 0.0, hip_z[0], about_toe=True)
        toe_off = need if math.isfinite(need) else 0.0
    needs = np.array(
        [
            _needed_pitch(x, z, h)
            for x, z, h in zip(dx[1:], smp.foot_pos_m[1:, k, 2], hip_z[1:], strict=True)
        ]
    )
    # the amplitude from the samples on the profile's plateau (where the pitch is near its
    # amplitude; before it the toe-off's pitch, after it the landing); samples out of the
    # planar leg's reach (the hip lower or nearer in reality) say nothing
    use = np.isfinite(needs)
    ratio = np.where(use, needs, 0.0) / _PITCH[_ON_PLATEAU][: needs.size]
    pitch = float(min(ratio.max(), MAX_FOOT_PITCH_RAD)) if use.any() else 0.0
    if not swing.raised and toe_off < MIN_TOE_OFF_RAD:
        toe_off = 0.0  # an ordinary step's few degrees are not worth a heel lift
    if toe_off < MIN_ANGLE_RAD and pitch < MIN_ANGLE_RAD:
        return swing
    # the pitched toe tip hangs lower than the level sole: dz grows by that drop, up to the
    # highest swing the leg can follow
    dz = pitched_dz_m(swing.dz_m, pitch)  # dz itself for a level foot
    return SwingParameters(dz, swing.dy_m, swing.com_height_m, pitch, toe_off)
