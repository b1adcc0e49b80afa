"""dw_d/dp and dwd_d/dp: how the step's task references move with its parameters (eq. 15's
inputs).

The references' rotations (yaws) do not depend on p; the swing foot's rows are linear in the
control-point offsets (`SwingFootTrajectory.dpos_doffsets`, `dvel_doffsets`, exact); the CoM
rows by finite differences of the pattern, as the paper does (the three-mass collocation
couples them to H and, weakly, to the swing).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.swing_spline import SwingFootTrajectory
from planner.walking_pattern import FEET, StepParams, StepPattern


@dataclass
class ReferenceSensitivity:
    """dw_d/dp and dwd_d/dp on the prediction grid, in `TaskReference`'s storage order.

    Attributes:
        d_pos: d ref.pos / dp (n, 9, m): CoM, left sole, right sole positions [m per unit p].
        d_vel: d ref.vel / dp (n, 18, m): task velocity rows [m/s or rad/s per unit p].
    """

    d_pos: np.ndarray
    d_vel: np.ndarray


def movement_jacobian(apply: Callable[[np.ndarray], StepParams], p: np.ndarray) -> np.ndarray:
    """d [vertical offsets (3), sagittal offsets (3)] / dp (6, m) of a parameterisation.

    `apply(p)` maps p to the step's `StepParams`; the offsets are affine in p for every
    parameterisation shipped (n3: fixed factors, n7: the identity), so unit differences are
    exact (up to rounding).
    """
    p = np.asarray(p, float)

    def offsets(x: np.ndarray) -> np.ndarray:
        mv = apply(x).movement
        return np.array([*mv.vertical_m, *mv.sagittal_m])

    base = offsets(p)
    out = np.empty((6, p.size))
    for j in range(p.size):
        e = p.copy()
        e[j] += 1.0
        out[:, j] = offsets(e) - base
    return out


def foot_pose(f) -> tuple[float, float, float, float]:
    """(x, y, z, yaw) of a foothold [m, rad]."""
    return (f.x, f.y, f.z, f.yaw)


def reference_sensitivity(
    pattern_of: Callable[[np.ndarray], StepPattern],
    p: np.ndarray,
    d_offsets_dp: np.ndarray,
    t_s: np.ndarray,
    *,
    pattern: StepPattern | None = None,
    fd_step: float = 1e-4,
    central: bool = False,
) -> ReferenceSensitivity:
    """dw_d/dp, dwd_d/dp at the sample times `t_s` (n,) of the pattern `pattern_of(p)`.

    Args:
        pattern_of: p -> the step's pattern (`traj` of the parameterised step).
        p: Parameter set (m,).
        d_offsets_dp: d [dz1..3, dy1..3] / dp (6, m), see :func:`movement_jacobian`.
        t_s: Sample times [s] (the prediction grid without its end point).
        pattern: `pattern_of(p)` if already built.
        fd_step: Finite-difference step of the CoM rows (parameter units).
        central: Central instead of forward differences for the CoM rows (2m patterns).
    """
    p = np.asarray(p, float)
    m, n = p.size, t_s.size
    pattern = pattern if pattern is not None else pattern_of(p)
    d_pos = np.zeros((n, 9, m))
    d_vel = np.zeros((n, 18, m))
    # CoM rows: finite differences of the pattern
    base = None if central else pattern.sample(t_s)
    for j in range(m):
        e = np.zeros(m)
        e[j] = fd_step
        plus = pattern_of(p + e).sample(t_s)
        minus = pattern_of(p - e).sample(t_s) if central else base
        scale = 1.0 / (2.0 * fd_step if central else fd_step)
        d_pos[:, 0:3, j] = (plus.com_pos_m - minus.com_pos_m) * scale
        d_vel[:, 0:3, j] = (plus.com_vel_mps - minus.com_vel_mps) * scale
    # swing rows: the spline is linear in the offsets
    if pattern.swing_foot is not None and pattern.steps:
        k = FEET.index(pattern.swing_foot)
        t0, t1 = pattern.t_swing_start_s, pattern.t_end_s
        sel = np.flatnonzero((t_s >= t0) & (t_s < t1))
        if sel.size:
            swing = SwingFootTrajectory(
                foot_pose(pattern.state.feet[pattern.swing_foot]),
                foot_pose(pattern.steps[0].foothold),
                t1 - t0,
                t_s[sel] - t0,
            )
            d_pos[sel, 3 + 3 * k : 6 + 3 * k] = swing.dpos_doffsets @ d_offsets_dp
            d_vel[sel, 6 + 6 * k : 9 + 6 * k] = swing.dvel_doffsets @ d_offsets_dp
    return ReferenceSensitivity(d_pos, d_vel)
