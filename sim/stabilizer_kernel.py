"""Compiled foot turn of the stabiliser's ankle strategy (`Stabilizer.update`).

A loaded support foot's reference turns by the stabiliser's roll and pitch: R_f Rx(roll)
Ry(pitch), and its angular velocity gains the rates along the foot's x and y axes. In
numpy that is two 3 x 3 matrices built and multiplied per foot and tick (a tenth of the
stabiliser's time); here one compiled call with the same arithmetic (the products through
BLAS as numpy's, libm's cos and sin as Python's), the same to the bit
(`tests/test_stabilizer.py`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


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


__all__ = ["turn_foot"]
