"""Hard joint limits in the control law: clamping in the task solve.

The robot's own controller keeps every joint 5 degrees inside its measured range (2 for
shoulder adduction, whose range ends 1.5 degrees past zero); the prediction's verdict
checks the same margins. The law's joint-limit criterion (a nullspace gradient) only pushes
joints back softly: with a demanding task (the trailing leg of a step over an obstacle) it
lets them leave their ranges. So after each solve of eq. (10) the law clamps:

1. q_next = q + dt qd of the limited joints is checked against the margined range (less a
   small inset, so that the clamped joint stays strictly inside it);
2. the joints that would leave it get a fixed rate that stops them at the bound,
   qd_c = (bound - q) / dt (a joint already outside returns at (bound - q) / T_return),
   and their columns leave the task Jacobian;
3. the rest solve the tasks that remain, with the clamped joints' motion accounted for and
   the task rows weighted (W: the swing foot's orientation rows yield first, weight
   :data:`SWING_ROTATION_WEIGHT`, the positions and the upper body hold):
   qd_f = (W J_f)^T y - g_f,  ((W J_f)(W J_f)^T + lambda^2 I) y = W (xd - J_c qd_c) + W J_f g_f;
4. repeat while further joints would leave their ranges (at most `max_rounds`).

This is the "saturation in the nullspace" idea (Flacco, De Luca, Khatib 2015) without its
task scaling: when the tasks cannot be met inside the limits, the task error grows and the
prediction's verdict says so. A QP with the limits as inequalities (daqp, as mink and pink
do) gives the same answer when the set of active limits is right; measured on this
robot's 26 DoF, a clamp round costs one 18 x 18 Cholesky solve (about 15 us) and is only
paid at steps where a joint reaches its bound, while a QP costs more on every tick.
"""

from __future__ import annotations

import math

import numpy as np

from robot.model import JOINT_NAMES

#: Weight of the swing foot's orientation rows in the clamped solve: when a joint of the
#: swing leg stops at its bound, the foot's pitch and roll give way before its position.
SWING_ROTATION_WEIGHT = 0.1
#: Joints stay this far inside their measured ranges (the robot's controller: 5 degrees).
JOINT_MARGIN_RAD = math.radians(5.0)
#: ... and this far for shoulder adduction (its range ends 1.5 degrees past zero).
SHOULDER_ADDUCTION_MARGIN_RAD = math.radians(2.0)


def joint_margins_rad() -> np.ndarray:
    """The margin of each joint in the robot's joint order (n_joints,) [rad]."""
    return np.array(
        [
            SHOULDER_ADDUCTION_MARGIN_RAD
            if name.endswith("shoulder_adduction")
            else JOINT_MARGIN_RAD
            for name in JOINT_NAMES
        ]
    )


class JointLimitClamp:
    """Clamps a solution of eq. (10) at the margined joint ranges (module docstring).

    Args:
        lower_rad, upper_rad: The joints' ranges (n_joints,) [rad] (pinocchio's limits).
        limited: Which joints are clamped (n_joints,) bool (not the held or prescribed ones).
        inset_rad: How far inside the margined range a clamped joint stops [rad].
        return_time_s: A joint found outside the margined range returns at this rate [s].
        max_rounds: Clamp rounds per call.
        damping: lambda of the clamped solve: with a joint of a leg clamped, that foot's 6D
            task loses a DoF it needs, and the law's small damping would turn the
            near-singular rest into large rates; this one bounds them (and lets the task
            error grow instead, which the prediction's verdict reads).

    The clamp runs inside the law's compiled call (`robot/control_law_kernel.py`, `_clamp`);
    this object holds its parameters and, after a call that clamped (`n_clamped` > 0):
    `clamped` (nv,) bool, `gain` (nv,) the clamped rates' derivative d qd_c / d q_c [1/s]
    (-1/dt, or -1/T_return outside the range), `J_free` (18, nv) the weighted task Jacobian
    W J without the clamped columns (`row_weight` (18,): W), `g_free` (nv,) the nullspace
    gradient without them, `v_clamped` (nv,) the clamped rates (zero elsewhere).
    """

    def __init__(
        self,
        lower_rad: np.ndarray,
        upper_rad: np.ndarray,
        limited: np.ndarray,
        *,
        inset_rad: float = math.radians(0.05),
        return_time_s: float = 0.05,
        max_rounds: int = 6,
        damping: float = 0.03,
    ) -> None:
        margin = joint_margins_rad() + inset_rad
        self.lo = np.asarray(lower_rad, float) + margin
        self.hi = np.asarray(upper_rad, float) - margin
        self.limited = np.asarray(limited, bool)
        self.return_time_s = return_time_s
        self.max_rounds = max_rounds
        self.lam2_eye = damping**2 * np.eye(18)
        nj = self.lo.size
        nv = nj + 6
        self.clamped = np.zeros(nv, bool)
        self.gain = np.zeros(nv)
        self.v_clamped = np.zeros(nv)
        self.J_free = np.zeros((0, nv))
        self.g_free = np.zeros(nv)
        self.n_clamped = 0
        self.row_weight = np.ones(18)  # W of the clamped solve (set per call by the law)
