"""Stepping over low obstacles: how high and deep an obstacle may be, and the swing for it.

When the nominal swing of a step (dz = 0.03 m, dy = 0) would hit a low obstacle, the step
planner (:mod:`planner.astar_footsteps`) raises the swing: it sets the vertical offset dz of
the middle swing control point above the straight line lift-off -> touch-down and the
sagittal offset dy along the step (both kept in the foothold's
:attr:`~planner.footstep_plan.Foothold.swing`, which is then a ``step_over``), and it may
lengthen the step so that lift-off lies behind and touch-down in front of the obstacle with
margins for heel and toe (the sole margin of :mod:`planner.foothold_validity`).

Kinematic limits (:func:`derive_step_over_limits`, computed with pinocchio from
``sim/assets/lola.xml``; every joint kept :data:`JOINT_MARGIN_RAD` = 5 deg inside its range,
as the controller does, hip rotation/adduction, pelvis and toe joints at zero, torso
upright, all in the sagittal plane of each leg):

* Walking posture: both soles flat under the hips, knees bent equally, the torso lowered
  until the whole-body CoM is 0.88 m above the soles (the nominal walking height). This
  puts the hip joints 0.8220 m above the soles (knees at 57.4 deg).
* Highest swing sole (:data:`MAX_SWING_SOLE_HEIGHT_M`): the stance leg holds the hips at
  that walking height; the swing foot is at mid-step (its sole centre under the hip). Over
  hip flexion in [-39.9, 87] deg, knee in [0.5, 115] deg and ankle flexion in [-38.8, 44]
  deg (a 400 x 400 x 120 grid) the lowest point of the rigid sole (heel or toe corner)
  reaches at most **0.2358 m** above the floor, at hip flexion 55 deg, knee 114.5 deg,
  ankle 43 deg: knee and ankle ranges bind (the toe points down a little).
* Highest obstacle (:data:`MAX_STEP_OVER_HEIGHT_M`): that height minus the vertical sole
  margin :data:`STEP_OVER_MARGIN_M` (0.03 m) and a safety margin :data:`SAFETY_MARGIN_M`
  (0.05 m; the swing spline passes the obstacle below its peak and the real leg also has
  to carry the trailing foot over): **0.1558 m**.
* Longest step (:data:`MAX_STEP_LENGTH_KINEMATIC_M`): both soles flat on the floor, the hip
  midway between them, the torso height again chosen for the CoM at 0.88 m; bisection on
  the distance between the sole frames until a joint leaves its range: **0.8061 m** (both
  knees reach their lower bound, ~0.5 deg, i.e. straight; hip flexion +-29 deg). That
  length minus the safety margin, :data:`MAX_STEP_OVER_LENGTH_M` = **0.7561 m**, is the
  static bound. A static posture with straight knees cannot be walked through: in the
  double support the hip has to move on from behind the step's midpoint to ahead of it.
* Longest walked step (:data:`MAX_DYNAMIC_STEP_OVER_LENGTH_M`, stance to foothold, what
  the planner's step-over actions reach): both soles flat, the hip at the walking height,
  every sagittal leg joint within its shrunk range (both legs in reach) with the hip from
  :data:`DOUBLE_SUPPORT_HIP_TRAVEL` (0.1) of the step behind the midpoint to as far ahead
  of it (the double support carries the CoM on from the rear half of the step to the
  front half); bisection: **0.6718 m**. The rear leg binds: its knee reaches its shrunk
  bound (straight) with the hip at 60 % of the step. (It was a guessed 0.55 m, which kept
  the trailing foot of a 0.15 m bar too close to the bar.)
* Deepest obstacle (:data:`MAX_STEP_OVER_DEPTH_M`): the obstacle must fit between the toe
  of the stance foot and the heel of the landing foot of the longest step, each with the
  sole margin (0.02 m): 0.7561 - 0.26 (sole length) - 2 x 0.02 = **0.4561 m**.

Obstacles higher or deeper than that are walked around. The numbers are recorded as
constants (so the planner does not need pinocchio); ``tests/test_astar_footsteps.py``
recomputes them with :func:`derive_step_over_limits`.

Swing design (:func:`design_step_over`): the unit-swing profile of the walking pattern
(:data:`planner.swing_spline.DEFAULT_SWING_SPLINE` with the control-point factors of
:class:`planner.walking_pattern.WalkingConfig`) is linear in dz and dy, so for a given dy
the smallest dz that keeps the sole :data:`STEP_OVER_MARGIN_M` (0.03 m) above the
obstacle's top wherever the foot (with its sole margin) is over the obstacle is one
division, and dz is at least the top plus :data:`STEP_OVER_CLEARANCE_M` (0.05 m): dz is
the clearance the obstacle needs, not the largest the leg can do. dy is
chosen on a 2.5 cm grid up to :data:`MAX_SAGITTAL_OFFSET_M` (and at most
:data:`MAX_SAGITTAL_RATIO` of the swing length, so the foot always moves forward) for the
smallest dz + :data:`BACKWARD_DY_COST` x max(0, -dy), the smallest |dy| on a tie. The step
is rejected when the swing peak would exceed
:data:`MAX_SWING_SOLE_HEIGHT_M`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.exceptions import PlanningError
from planner.swing_parameters import (
    NOMINAL_COM_HEIGHT_M,
    NOMINAL_DZ_M,
    SAGITTAL_FACTORS,
    VERTICAL_FACTORS,
)
from planner.swing_spline import DEFAULT_SWING_SPLINE
from robot.model import SOLE_BACK_M, SOLE_FRONT_M, SOLE_HALF_WIDTH_M

JOINT_MARGIN_RAD = math.radians(5.0)  # the controller keeps joints this far inside [rad]
SAFETY_MARGIN_M = 0.05  # subtracted from the kinematic extremes [m]
STEP_OVER_MARGIN_M = 0.03  # least sole height above an obstacle's top (kinematic limit) [m]
# The swing design's dz is at least the obstacle's top plus this [m] (the sole itself keeps
# STEP_OVER_MARGIN_M above the top wherever it is over the obstacle).
STEP_OVER_CLEARANCE_M = 0.05
# The hip travels this share of the step on each side of the midpoint in the double support
# of the longest walked step (derive_step_over_limits).
DOUBLE_SUPPORT_HIP_TRAVEL = 0.1

# Results of derive_step_over_limits() (see the module docstring), recomputed in the tests.
WALKING_HIP_HEIGHT_M = 0.8220
MAX_SWING_SOLE_HEIGHT_M = 0.2358
MAX_STEP_LENGTH_KINEMATIC_M = 0.8061
MAX_STEP_OVER_HEIGHT_M = MAX_SWING_SOLE_HEIGHT_M - STEP_OVER_MARGIN_M - SAFETY_MARGIN_M
MAX_STEP_OVER_LENGTH_M = MAX_STEP_LENGTH_KINEMATIC_M - SAFETY_MARGIN_M
# Longest step-over step the planner uses, stance to foothold [m] (see the module docstring).
MAX_DYNAMIC_STEP_OVER_LENGTH_M = 0.6718

# Sole geometry (robot.model, read from the MJCF's foot and toe boxes) [m].
SOLE_WIDTH_M = 2.0 * SOLE_HALF_WIDTH_M
SOLE_MARGIN_M = 0.02  # free floor around the sole of a foothold [m]
MAX_STEP_OVER_DEPTH_M = MAX_STEP_OVER_LENGTH_M - (SOLE_BACK_M + SOLE_FRONT_M) - 2.0 * SOLE_MARGIN_M

MAX_SAGITTAL_OFFSET_M = 0.3  # largest |dy| the design uses [m]
# A backward dy (the foot rises before it moves forward) lowers the dz an obstacle's near
# edge needs, but keeps a trailing foot behind the hip, high, for longer, where its ankle and
# knee run out of range: the design weighs it as this many metres of dz per metre of dy.
BACKWARD_DY_COST = 0.5
# |dy| at most this fraction of the swing length keeps the foot moving forward all the
# swing (the profile's limit is 0.409).
MAX_SAGITTAL_RATIO = 0.4
# dy candidates of the design [m], smallest |dy| first (the first smallest dz wins).
_DY_CANDIDATES = tuple(
    sorted(np.round(np.arange(-12, 13) * 0.025, 6).tolist(), key=lambda v: (abs(v), v))
)

#: The dy candidates [m] in the design's order (public for the compiled design,
#: `planner.step_over_kernel`).
DY_CANDIDATES_M = _DY_CANDIDATES

_PROFILE_SAMPLES = 101
_LEG_JOINTS = ("hip_flexion", "knee", "ankle_flexion")


@dataclass(frozen=True)
class StepOverLimits:
    """What :func:`derive_step_over_limits` computes (all in [m], angles in [rad]).

    Attributes:
        walking_hip_height_m: Hip joints above the soles in the walking posture.
        walking_knee_rad: Knee angle of the walking posture.
        max_swing_sole_height_m: Highest lowest-sole-point of the swing foot at mid-step.
        max_step_length_kinematic_m: Longest distance between the sole frames in double
            support at the walking CoM height.
        max_step_over_height_m: Highest obstacle to step over.
        max_step_over_length_m: Longest step-over step.
        max_step_over_depth_m: Deepest obstacle (extent along the step) to step over.
        max_walked_step_length_m: Longest step whose double support the hip can travel
            through (:data:`MAX_DYNAMIC_STEP_OVER_LENGTH_M`).
    """

    walking_hip_height_m: float
    walking_knee_rad: float
    max_swing_sole_height_m: float
    max_step_length_kinematic_m: float
    max_step_over_height_m: float
    max_step_over_length_m: float
    max_step_over_depth_m: float
    max_walked_step_length_m: float


def leg_ik(dx: float, h: float, thigh: float, shank: float) -> tuple[float, float, float] | None:
    """Planar leg IK: ankle ``dx`` ahead of and ``h`` below the hip, sole flat.

    Returns (hip flexion, knee, ankle flexion) [rad] (flexion positive forward, knee
    positive bending, ankle positive toes up), or None when out of reach.
    """
    d2 = dx * dx + h * h
    cos_k = (d2 - thigh * thigh - shank * shank) / (2.0 * thigh * shank)
    if cos_k > 1.0:
        return None
    k = math.acos(max(-1.0, cos_k))
    a = math.atan2(dx, h) + math.atan2(shank * math.sin(k), thigh + shank * math.cos(k))
    return a, k, k - a


class _SagittalLegs:
    """The robot model's sagittal leg chain (pinocchio, imported here so that the planner
    itself does not depend on it) for :func:`derive_step_over_limits`: segment lengths
    [m], the joint ranges shrunk by :data:`JOINT_MARGIN_RAD`, and postures with the
    whole-body CoM at ``com_height_m`` [m]."""

    def __init__(self, com_height_m: float) -> None:
        import pinocchio as pin

        from robot.kinematics import load_pin_model

        self.pin = pin
        self.com_height_m = com_height_m
        model = self.model = load_pin_model()
        self.data = model.createData()
        self.lo = model.lowerPositionLimit + JOINT_MARGIN_RAD
        self.hi = model.upperPositionLimit - JOINT_MARGIN_RAD
        self.thigh = -float(model.jointPlacements[model.getJointId("left_knee")].translation[2])
        ankle = model.getJointId("left_ankle_adduction")
        self.shank = -float(model.jointPlacements[ankle].translation[2])
        self.sole_frame = model.getFrameId("left_sole")
        self.ankle_to_sole = -float(model.frames[self.sole_frame].placement.translation[2])
        hip = model.getJointId("left_hip_rotation")
        self.hip_below_root = -float(model.jointPlacements[hip].translation[2])
        self.leg_q = [self.jq(f"{side}_{j}") for side in ("left", "right") for j in _LEG_JOINTS]

    def jq(self, name: str) -> int:
        """Index of joint ``name`` in q."""
        return self.model.idx_qs[self.model.getJointId(name)]

    def configuration(self, root_z: float, legs: dict) -> np.ndarray:
        """q with the root at height ``root_z`` [m] and each side's (hip flexion, knee,
        ankle flexion) [rad] from ``legs``."""
        q = self.pin.neutral(self.model)
        q[2] = root_z
        for side, (a, k, p) in legs.items():
            q[self.jq(f"{side}_hip_flexion")] = a
            q[self.jq(f"{side}_knee")] = k
            q[self.jq(f"{side}_ankle_flexion")] = p
        return q

    def in_limits(self, q: np.ndarray) -> bool:
        """The sagittal leg joints (the only ones moved) within their shrunk ranges."""
        leg_q, lo, hi = self.leg_q, self.lo, self.hi
        return bool(np.all(q[leg_q] >= lo[leg_q] - 1e-12) and np.all(q[leg_q] <= hi[leg_q] + 1e-12))

    def _com_z(self, root_z: float, half_step: float) -> float | None:
        """CoM height [m] with the root at ``root_z`` and the soles flat ``half_step``
        before / behind the hip; None when out of reach."""
        h = root_z - self.hip_below_root - self.ankle_to_sole
        front = leg_ik(half_step, h, self.thigh, self.shank)
        rear = leg_ik(-half_step, h, self.thigh, self.shank)
        if front is None or rear is None:
            return None
        q = self.configuration(root_z, {"left": front, "right": rear})
        return float(self.pin.centerOfMass(self.model, self.data, q)[2])

    def stance_at_com(self, half_step: float) -> tuple[float, np.ndarray] | None:
        """Root height and q with both soles flat ``half_step`` before/behind the hip and
        the CoM at ``com_height_m``; None when out of reach."""
        thigh, shank, base = self.thigh, self.shank, self.hip_below_root + self.ankle_to_sole
        reach = thigh + shank
        if half_step >= reach:
            return None
        # Highest root with both ankles in reach; the CoM rises with the root.
        z_hi = base + math.sqrt(reach * reach - half_step * half_step)
        z_hi -= 1e-9
        z_lo = base + 0.1 * reach
        top = self._com_z(z_hi, half_step)
        if top is None or top < self.com_height_m:
            return None
        for _ in range(60):
            mid = 0.5 * (z_lo + z_hi)
            c = self._com_z(mid, half_step)
            if c is not None and c > self.com_height_m:
                z_hi = mid
            else:
                z_lo = mid
        root_z = 0.5 * (z_lo + z_hi)
        h = root_z - self.hip_below_root - self.ankle_to_sole
        front, rear = leg_ik(half_step, h, thigh, shank), leg_ik(-half_step, h, thigh, shank)
        return root_z, self.configuration(root_z, {"left": front, "right": rear})


def _max_step_length(legs: _SagittalLegs) -> float:
    """Longest step [m]: bisection on the sole distance while the posture stays in limits."""

    def step_ok(length: float) -> bool:
        result = legs.stance_at_com(0.5 * length)
        return result is not None and legs.in_limits(result[1])

    l_lo, l_hi = 0.0, 2.0 * (legs.thigh + legs.shank)
    for _ in range(50):
        mid = 0.5 * (l_lo + l_hi)
        l_lo, l_hi = (mid, l_hi) if step_ok(mid) else (l_lo, mid)
    return l_lo


def _max_walked_step_length(legs: _SagittalLegs, hip_height: float) -> float:
    """Longest step [m] whose double support keeps both flat-footed legs in reach and
    within their shrunk ranges with the hip at ``hip_height`` [m] above the soles,
    :data:`DOUBLE_SUPPORT_HIP_TRAVEL` of the step behind and ahead of the midpoint."""
    lo, hi, jq = legs.lo, legs.hi, legs.jq
    h = hip_height - legs.ankle_to_sole
    names = ("left_hip_flexion", "left_knee", "left_ankle_flexion")
    lo3 = np.array([lo[jq(n)] for n in names])
    hi3 = np.array([hi[jq(n)] for n in names])

    def fits(length: float) -> bool:
        for ahead in (0.5 - DOUBLE_SUPPORT_HIP_TRAVEL, 0.5 + DOUBLE_SUPPORT_HIP_TRAVEL):
            for dx in (-ahead * length, (1.0 - ahead) * length):  # rear, front ankle
                ik = leg_ik(dx, h, legs.thigh, legs.shank)
                if ik is None or np.any(np.array(ik) < lo3 - 1e-12) or np.any(ik > hi3 + 1e-12):
                    return False
        return True

    l_lo, l_hi = 0.0, 2.0 * (legs.thigh + legs.shank)
    for _ in range(50):
        mid = 0.5 * (l_lo + l_hi)
        l_lo, l_hi = (mid, l_hi) if fits(mid) else (l_lo, mid)
    return l_lo


def _max_swing_sole(legs: _SagittalLegs, root_z: float, hip_height: float) -> float:
    """Highest lowest-sole-point [m] of the swing foot at mid-step: a grid over hip
    flexion, knee and ankle of the swing leg, its optimum checked with the full model.

    Raises:
        PlanningError: the planar chain disagrees with pinocchio.
    """
    lo, hi, jq = legs.lo, legs.hi, legs.jq
    thigh, shank, ankle_to_sole = legs.thigh, legs.shank, legs.ankle_to_sole
    a = np.linspace(lo[jq("left_hip_flexion")], hi[jq("left_hip_flexion")], 400)[:, None, None]
    k = np.linspace(lo[jq("left_knee")], hi[jq("left_knee")], 400)[None, :, None]
    p = np.linspace(lo[jq("left_ankle_flexion")], hi[jq("left_ankle_flexion")], 120)[None, None, :]
    ankle_x = thigh * np.sin(a) + shank * np.sin(a - k)  # ahead of the hip
    ankle_z = hip_height - thigh * np.cos(a) - shank * np.cos(a - k)  # above the floor
    pitch = a - k + p  # toes-up pitch of the foot
    sole_x = ankle_x + ankle_to_sole * np.sin(pitch)
    sole_z = ankle_z - ankle_to_sole * np.cos(pitch)
    centre_x = sole_x + 0.5 * (SOLE_FRONT_M - SOLE_BACK_M) * np.cos(pitch)
    heel_z = sole_z - SOLE_BACK_M * np.sin(pitch)
    toe_z = sole_z + SOLE_FRONT_M * np.sin(pitch)
    lowest = np.minimum(heel_z, toe_z)
    lowest = np.where(np.abs(centre_x) <= 0.01, lowest, -np.inf)  # mid-step: under the hip
    best = np.unravel_index(int(np.argmax(lowest)), lowest.shape)
    # Check the grid optimum with the full model: the sole frame where the planar chain says.
    q_swing = legs.configuration(
        root_z,
        {
            "right": leg_ik(0.0, hip_height - ankle_to_sole, thigh, shank),
            "left": (float(a[best[0], 0, 0]), float(k[0, best[1], 0]), float(p[0, 0, best[2]])),
        },
    )
    legs.pin.framesForwardKinematics(legs.model, legs.data, q_swing)
    sole_pin_z = float(legs.data.oMf[legs.sole_frame].translation[2])
    if abs(sole_pin_z - float(sole_z[best])) > 1e-6:
        raise PlanningError(
            f"planar leg chain disagrees with pinocchio: sole z {float(sole_z[best]):.6f} m "
            f"vs {sole_pin_z:.6f} m"
        )
    return float(lowest[best])


def derive_step_over_limits(com_height_m: float = NOMINAL_COM_HEIGHT_M) -> StepOverLimits:
    """Compute the step-over limits from the robot model (see the module docstring).

    Needs pinocchio and ``robot.kinematics`` (imported on the call, so that the planner
    itself does not depend on them).

    Raises:
        PlanningError: the robot cannot stand with its CoM at ``com_height_m`` [m].
    """
    legs = _SagittalLegs(com_height_m)
    walking = legs.stance_at_com(0.0)
    if walking is None:
        raise PlanningError(f"the robot cannot stand with its CoM at {com_height_m} m")
    root_z, q_walk = walking
    hip_height = root_z - legs.hip_below_root
    walking_knee = float(q_walk[legs.jq("left_knee")])
    max_length = _max_step_length(legs)
    max_sole = _max_swing_sole(legs, root_z, hip_height)
    max_over_length = max_length - SAFETY_MARGIN_M
    return StepOverLimits(
        walking_hip_height_m=hip_height,
        walking_knee_rad=walking_knee,
        max_swing_sole_height_m=max_sole,
        max_step_length_kinematic_m=max_length,
        max_step_over_height_m=max_sole - STEP_OVER_MARGIN_M - SAFETY_MARGIN_M,
        max_step_over_length_m=max_over_length,
        max_step_over_depth_m=max_over_length - (SOLE_BACK_M + SOLE_FRONT_M) - 2.0 * SOLE_MARGIN_M,
        max_walked_step_length_m=_max_walked_step_length(legs, hip_height),
    )


# --------------------------------------------------------------------------------------
# The swing profile of the walking pattern, per unit offset.


def _unit_profile(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sample times and the swing's per-unit components at them, each (n,).

    Returns (tau, line, vertical, sagittal): the foot's position along the step is
    ``line * L + sagittal * dy`` from lift-off and its height above the line is
    ``vertical * dz`` (flat floor), for a step of horizontal length L.
    """
    tau = np.linspace(0.0, 1.0, n)
    basis = DEFAULT_SWING_SPLINE.basis(1.0, tau).pos_basis  # (n, 5)
    tau_c = np.asarray(DEFAULT_SWING_SPLINE.control_fractions)
    line = basis @ np.concatenate([[0.0, 1.0], tau_c])
    vertical = basis @ np.concatenate([[0.0, 0.0], VERTICAL_FACTORS])
    sagittal = basis @ np.concatenate([[0.0, 0.0], SAGITTAL_FACTORS])
    return tau, line, vertical, sagittal


TAU, LINE_PROFILE, VERTICAL_PROFILE, SAGITTAL_PROFILE = _unit_profile(_PROFILE_SAMPLES)
VERTICAL_PEAK = float(VERTICAL_PROFILE.max())  # swing peak above the line per unit dz
MAX_CLEARANCE_M = MAX_SWING_SOLE_HEIGHT_M / VERTICAL_PEAK  # largest dz the leg can follow


def pitched_dz_m(dz_m: float, pitch_rad: float) -> float:
    """The dz [m] that keeps the toe tip of a sole pitched `pitch_rad` toe down as high as
    the level sole of a swing with `dz_m`: the tip hangs SOLE_FRONT sin(pitch) lower, so dz
    grows by that, but not above the highest swing the leg can follow (MAX_CLEARANCE_M) nor
    below `dz_m`."""
    return max(dz_m, min(dz_m + SOLE_FRONT_M * math.sin(pitch_rad), MAX_CLEARANCE_M))


def swing_samples(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(line, vertical, sagittal) profiles at ``n`` interior unit-swing times, each (n,)."""
    tau = (np.arange(n) + 1.0) / (n + 1.0)
    basis = DEFAULT_SWING_SPLINE.basis(1.0, tau).pos_basis
    tau_c = np.asarray(DEFAULT_SWING_SPLINE.control_fractions)
    return (
        basis @ np.concatenate([[0.0, 1.0], tau_c]),
        basis @ np.concatenate([[0.0, 0.0], VERTICAL_FACTORS]),
        basis @ np.concatenate([[0.0, 0.0], SAGITTAL_FACTORS]),
    )


@dataclass(frozen=True)
class StepOverDesign:
    """Swing parameters of a step over an obstacle.

    Attributes:
        dz_m: Middle vertical control point above the line lift-off -> touch-down [m].
        dy_m: Middle sagittal control point ahead of the line [m].
    """

    dz_m: float
    dy_m: float


def design_step_over(
    swing_length_m: float, intervals: list[tuple[float, float, float]]
) -> StepOverDesign | None:
    """The lowest swing that carries the foot over obstacles on a straight step.

    Args:
        swing_length_m: Horizontal distance lift-off -> touch-down of the sole frame [m].
        intervals: Per obstacle (start [m], end [m], top height [m]): the obstacle's extent
            along the step measured from the lift-off sole frame, and its highest z above
            the floor.

    Returns:
        The design, or None when an obstacle is too high or too deep
        (:data:`MAX_STEP_OVER_HEIGHT_M`, :data:`MAX_STEP_OVER_DEPTH_M`), or the needed
        swing exceeds :data:`MAX_SWING_SOLE_HEIGHT_M`.
    """
    if not intervals:
        return StepOverDesign(NOMINAL_DZ_M, 0.0)
    for start, end, top in intervals:
        if top > MAX_STEP_OVER_HEIGHT_M or end - start > MAX_STEP_OVER_DEPTH_M:
            return None
    best: StepOverDesign | None = None
    best_cost = math.inf
    for dy in _DY_CANDIDATES:
        if abs(dy) > MAX_SAGITTAL_RATIO * swing_length_m + 1e-12:
            continue
        s = LINE_PROFILE * swing_length_m + SAGITTAL_PROFILE * dy  # sole frame along the step
        dz = NOMINAL_DZ_M
        for start, end, top in intervals:
            over = (s + SOLE_FRONT_M + SOLE_MARGIN_M > start) & (
                s - SOLE_BACK_M - SOLE_MARGIN_M < end
            )
            if not np.any(over):
                continue
            lowest = float(VERTICAL_PROFILE[over].min())
            if lowest <= 1e-6:  # the foot is over the obstacle at lift-off or touch-down
                dz = math.inf
                break
            dz = max(dz, (top + STEP_OVER_MARGIN_M) / lowest, top + STEP_OVER_CLEARANCE_M)
        cost = dz + BACKWARD_DY_COST * max(-dy, 0.0)
        if dz * VERTICAL_PEAK <= MAX_SWING_SOLE_HEIGHT_M and (best is None or cost < best_cost):
            best, best_cost = StepOverDesign(float(dz), float(dy)), cost
    return best


__all__ = [
    "MAX_CLEARANCE_M",
    "MAX_DYNAMIC_STEP_OVER_LENGTH_M",
    "MAX_STEP_LENGTH_KINEMATIC_M",
    "MAX_STEP_OVER_DEPTH_M",
    "MAX_STEP_OVER_HEIGHT_M",
    "MAX_STEP_OVER_LENGTH_M",
    "MAX_SWING_SOLE_HEIGHT_M",
    "SOLE_BACK_M",
    "SOLE_FRONT_M",
    "SOLE_MARGIN_M",
    "SOLE_WIDTH_M",
    "STEP_OVER_CLEARANCE_M",
    "StepOverDesign",
    "StepOverLimits",
    "derive_step_over_limits",
    "pitched_dz_m",
    "design_step_over",
    "design_step_over_batch",
    "swing_samples",
]


def design_step_over_batch(
    swing_length_m: np.ndarray,
    start_m: np.ndarray,
    end_m: np.ndarray,
    top_m: np.ndarray,
    hit: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`design_step_over` for many steps at once. The readable formulation: the
    planner's search runs the compiled :func:`planner.step_over_kernel.raised_swings`,
    which a test holds equal to this to the bit.

    Args:
        swing_length_m: (k,) horizontal swing lengths [m].
        start_m, end_m, top_m: (k, m) obstacle intervals along each step and tops [m].
        hit: (k, m) bool, which intervals apply to each step.

    Returns:
        (ok (k,) bool, dz (k,) [m], dy (k,) [m]); dz, dy are meaningful where ok.
    """
    length = np.asarray(swing_length_m, dtype=float)[:, None]  # (k, 1)
    any_hit = hit.any(axis=1)
    too_high = np.any(hit & (top_m > MAX_STEP_OVER_HEIGHT_M), axis=1)
    too_deep = np.any(hit & (end_m - start_m > MAX_STEP_OVER_DEPTH_M), axis=1)
    dys = np.broadcast_to(np.asarray(_DY_CANDIDATES)[None, :], (len(length), len(_DY_CANDIDATES)))
    allowed = np.abs(dys) <= MAX_SAGITTAL_RATIO * length + 1e-12  # (k, c)
    s = LINE_PROFILE[None, None, :] * length[:, :, None] + SAGITTAL_PROFILE * dys[:, :, None]
    s = s[:, :, :, None]  # (k, c, P, 1)
    over = (s + SOLE_FRONT_M + SOLE_MARGIN_M > start_m[:, None, None, :]) & (
        s - SOLE_BACK_M - SOLE_MARGIN_M < end_m[:, None, None, :]
    )
    over &= hit[:, None, None, :]  # (k, c, P, m)
    vert = np.min(  # (k, c, m)
        np.broadcast_to(VERTICAL_PROFILE[None, None, :, None], over.shape),
        axis=2,
        where=over,
        initial=np.inf,
    )
    need = np.where(
        np.isfinite(vert),
        np.maximum(
            (top_m[:, None, :] + STEP_OVER_MARGIN_M) / np.maximum(vert, 1e-12),
            top_m[:, None, :] + STEP_OVER_CLEARANCE_M,
        ),
        0.0,
    )
    need = np.where(np.isfinite(vert) & (vert <= 1e-6), np.inf, need)
    dz = np.maximum(need.max(axis=2), NOMINAL_DZ_M)  # (k, c)
    dz = np.where((dz * VERTICAL_PEAK <= MAX_SWING_SOLE_HEIGHT_M) & allowed, dz, np.inf)
    best = np.argmin(dz + BACKWARD_DY_COST * np.maximum(-dys, 0.0), axis=1)
    rows = np.arange(len(dz))
    dz_best, dy_best = dz[rows, best], dys[rows, best]
    ok = np.isfinite(dz_best) & ~too_high & ~too_deep & any_hit
    return ok, np.where(ok, dz_best, NOMINAL_DZ_M), np.where(ok, dy_best, 0.0)
