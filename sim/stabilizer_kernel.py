"""Compiled loops 2 and 3 of the stabiliser (`Stabilizer.update`): the ankle strategy's foot
turn and the force difference in double support.

A loaded support foot's reference turns by the stabiliser's roll and pitch: R_f Rx(roll)
Ry(pitch), and its angular velocity gains the rates along the foot's x and y axes. In
numpy that is two 3 x 3 matrices built and multiplied per foot and tick (a tenth of the
stabiliser's time); here one compiled call with the same arithmetic (the products through
BLAS as numpy's, libm's cos and sin as Python's), the same to the bit
(`tests/test_stabilizer_kernel.py`).

:func:`feet_loops` runs both loops of a tick as one call: the per-foot roll and pitch with
their filter and leak (and :func:`turn_foot`), then the force difference's height change.
As Python scalar code beside two kernel calls they were half of the stabiliser's tick; the
arithmetic is the same IEEE operations in the same order (the test compares a tick sequence
with the Python formulation to the bit).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sim.support_share import right_share


@njit(cache=True)
def turn_foot(rot, omega, roll_rad, pitch_rad, roll_rate_radps, pitch_rate_radps):
    """rot (3, 3) <- rot Rx(roll) Ry(pitch); omega (3,) += the rates along rot's x and y
    axes (rot as it was), both in place."""
    before = rot.copy()
    c, s = math.cos(roll_rad), math.sin(roll_rad)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    c, s = math.cos(pitch_rad), math.sin(pitch_rad)
    ry = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    rot[:] = np.dot(np.dot(before, rx), ry)
    omega += before[:, 0] * roll_rate_radps + before[:, 1] * pitch_rate_radps


#: The scalars of `feet_loops`' params, in order (StabilizerConfig's fields, then dt).
FEET_PARAMS = ("ankle_filter_s", "swing_leak_s", "force_gain_m_per_n_s", "force_leak_s",
               "max_height_diff_m", "dt_s")  # fmt: skip


@njit(cache=True)
def feet_loops(foot_rot_rad, height_m, ref_rot, ref_omega, ref_pos, ref_vel, in_contact,
               loaded, force_n, px, py, t_roll, t_pitch, params):  # fmt: skip
    """Loops 2 and 3 of one tick (`Stabilizer.update`), in place: the feet's roll and pitch
    changes foot_rot_rad (2, 2) and the height difference height_m (1,) (the state), the
    reference's foot rotations ref_rot (2, 3, 3), rates ref_omega (2, 3), positions ref_pos
    (2, 3) and velocities ref_vel (2, 3); in_contact (2,) the plan's contacts, loaded (2,)
    and force_n (2, 3) the readings, (px, py) the desired CoP [m], (t_roll, t_pitch) the
    ankle strategy's target turn [rad]; params as :data:`FEET_PARAMS`."""
    filter_s, leak_s, gain_m_per_n_s, force_leak_s, max_height_m, dt = (
        params[0], params[1], params[2], params[3], params[4], params[5]
    )  # fmt: skip
    for k in range(2):
        if in_contact[k] and loaded[k]:
            g_roll, g_pitch, tc = t_roll, t_pitch, filter_s
        else:
            g_roll, g_pitch, tc = 0.0, 0.0, leak_s
        rate_roll = (g_roll - foot_rot_rad[k, 0]) / tc
        rate_pitch = (g_pitch - foot_rot_rad[k, 1]) / tc
        foot_rot_rad[k, 0] += rate_roll * dt
        foot_rot_rad[k, 1] += rate_pitch * dt
        if foot_rot_rad[k, 0] != 0.0 or foot_rot_rad[k, 1] != 0.0:
            turn_foot(ref_rot[k], ref_omega[k], foot_rot_rad[k, 0], foot_rot_rad[k, 1],
                      rate_roll, rate_pitch)  # fmt: skip
    h = height_m[0]
    if in_contact[0] and in_contact[1] and (loaded[0] or loaded[1]):
        ax, ay = ref_pos[0, 0], ref_pos[0, 1]
        bx, by = ref_pos[1, 0] - ax, ref_pos[1, 1] - ay
        alpha = right_share(px, py, ax, ay, bx, by)
        fl, fr = force_n[0, 2], force_n[1, 2]
        f_total = fl + fr
        err = f_total * (1.0 - 2.0 * alpha) - (fl - fr)
        rate_z = gain_m_per_n_s * err - h / force_leak_s
    else:
        rate_z = -h / leak_s
    new_z = min(max_height_m, max(-max_height_m, h + rate_z * dt))
    rate_z = (new_z - h) / dt
    height_m[0] = new_z
    if new_z != 0.0:
        ref_pos[0, 2] -= 0.5 * new_z
        ref_pos[1, 2] += 0.5 * new_z
        ref_vel[0, 2] -= 0.5 * rate_z
        ref_vel[1, 2] += 0.5 * rate_z


__all__ = ["FEET_PARAMS", "feet_loops", "turn_foot"]
