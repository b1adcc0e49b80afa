"""Products of (N, 3) point arrays with 3-vectors and 3x3 matrices, without BLAS.

Why: ``points @ R.T`` with an inner dimension of 3 goes to BLAS, whose threads, on a machine
whose cores are busy with other work, made a 228,000-point transform take 46 ms instead of
3 ms (measured on the project's 2-core machine under load). Three broadcast
multiply-adds per output column do the same arithmetic in numpy's own loops.
"""

from __future__ import annotations

import numpy as np


def dot3(points: np.ndarray, vector) -> np.ndarray:
    """``points @ vector`` for points (N, 3) and a 3-vector. # (N,)"""
    v = np.asarray(vector, dtype=float)
    return points[:, 0] * v[0] + points[:, 1] * v[1] + points[:, 2] * v[2]


def transform(points: np.ndarray, rotation: np.ndarray, translation=None) -> np.ndarray:
    """``points @ rotation.T + translation`` for points (N, 3), rotation (3, 3). # (N, 3)"""
    r = np.asarray(rotation, dtype=float)
    out = points[:, 0:1] * r[:, 0] + points[:, 1:2] * r[:, 1] + points[:, 2:3] * r[:, 2]
    if translation is not None:
        out += np.asarray(translation, dtype=float)
    return out
