"""pinocchio's `exp3` (the rotation matrix of a rotation vector) as a numba function, to the
bit, for the control law's compiled call (`robot/control_law_kernel.py`).

The law rotates the swing foot's reference by exp3(beta * offset_rot) at every call in a
swing; through the bindings that call (its vector built in numpy, the matrix returned and
copied) cost about as much as the forward kinematics. Here it is pinocchio 4's
`exp3` (`pinocchio/src/spatial/explog.hxx`) in its order of operations:

    t2 = |v|^2 + eps^2,  t = sqrt(t2),
    a = (1 - cos t) / t2,  b = sin t / t,  c = cos t          (t > eps^(1/4))
    a = 1/2 - t2/24,       b = 1 - t2/6,   c = 1 - t2/2       (otherwise: Taylor)
    R = (a v) v^T + b [v]x + c I   (the skew terms added entry by entry, then c)

`tests/test_rotation_kernel.py` compares it with `pin.exp3` at random vectors of every
size, through both branches. numba's cache checks only the file that defines a kernel:
after editing this one, delete the cache (`find . -name "*.nb[ic]" -delete`) so that the
law's kernel, which calls it, recompiles.
"""

from __future__ import annotations

import math

from numba import njit

#: Machine epsilon of float64 (Eigen's NumTraits<double>::epsilon()).
_EPS = 2.220446049250313e-16
#: pinocchio's TaylorSeriesExpansion<double>::precision<3>(): eps^(1/4) = 2^-13.
_TAYLOR_T = 0.0001220703125


@njit(cache=True)
def exp3_into(v0, v1, v2, R):
    """R (3, 3) = exp3((v0, v1, v2)) [rad -> rotation], as pinocchio computes it."""
    t2 = (v0 * v0 + v1 * v1) + v2 * v2 + _EPS * _EPS
    t = math.sqrt(t2)
    st, ct = math.sin(t), math.cos(t)
    if t > _TAYLOR_T:
        a_vxvx = (1.0 - ct) / t2
        a_vx = st / t
    else:
        a_vxvx = 0.5 - t2 / 24.0
        a_vx = 1.0 - t2 / 6.0
        ct = 1.0 - t2 / 2.0
    v = (v0, v1, v2)
    for r in range(3):
        for c in range(3):
            R[r, c] = (a_vxvx * v[r]) * v[c]
    R[0, 1] -= a_vx * v2
    R[1, 0] += a_vx * v2
    R[0, 2] += a_vx * v1
    R[2, 0] -= a_vx * v1
    R[1, 2] -= a_vx * v0
    R[2, 1] += a_vx * v0
    R[0, 0] += ct
    R[1, 1] += ct
    R[2, 2] += ct


__all__ = ["exp3_into"]
