"""scipy's `cho_factor` / `cho_solve` for the sensitivities' small systems, without the
wrappers around the LAPACK calls.

`optimizer/velocity_tangent.py` factors a 6 x 6 and an 18 x 18 matrix and solves with them a
dozen times per integration step of the analytic gradient; scipy's functions spend most of
their time before LAPACK (looking the routine up, batch and layout handling). These make
the very calls scipy makes, `dpotrf(a, lower=0, clean=0)` and `dpotrs(c, b, lower=0)`, after
its finiteness check (`np.asarray_chkfinite`, a ValueError on infs or NaNs), and raise a
LinAlgError where it does, so the results are scipy's to the bit
(`tests/test_spd_solve.py`).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotrs

from optimizer.exceptions import OptimizerError


def cho_factor(a: np.ndarray) -> np.ndarray:
    """The upper Cholesky factor c of the symmetric positive definite a (n, n) in scipy's
    layout (`scipy.linalg.cho_factor(a)[0]`: the strict lower triangle keeps a's entries)."""
    c, info = dpotrf(np.asarray_chkfinite(a), lower=0, clean=0)
    if info > 0:
        raise np.linalg.LinAlgError(
            f"{info}-th leading minor of the array is not positive definite"
        )
    if info < 0:  # an illegal argument: cannot happen with the arguments above
        raise OptimizerError(f"LAPACK's dpotrf rejected argument {-info}")
    return c


def cho_solve(c: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x of a x = b from a's factor c (:func:`cho_factor`), b (n,) or (n, r):
    `scipy.linalg.cho_solve((c, False), b)`."""
    x, info = dpotrs(np.asarray_chkfinite(c), np.asarray_chkfinite(b), lower=0)
    if info != 0:  # an illegal argument: cannot happen with the arguments above
        raise OptimizerError(f"LAPACK's dpotrs rejected argument {-info}")
    return x


__all__ = ["cho_factor", "cho_solve"]
