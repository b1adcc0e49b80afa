"""optimizer/spd_solve.py: scipy's cho_factor and cho_solve, to the bit, errors included."""

import numpy as np
import pytest
from scipy.linalg import cho_factor as scipy_cho_factor
from scipy.linalg import cho_solve as scipy_cho_solve

from optimizer.spd_solve import cho_factor, cho_solve


def test_factor_and_solves_are_scipys_to_the_bit():
    """Random well and badly conditioned SPD systems of the sensitivities' sizes (6, 18),
    right-hand sides (n,) and (n, r), C and Fortran order: the same factor (both
    triangles) and the same solutions as scipy's, bit for bit."""
    rng = np.random.default_rng(16)
    for n in range(300):
        size = (6, 18)[n % 2]
        J = rng.standard_normal((size, size + 8)) * 10.0 ** rng.uniform(-3, 1, size)[:, None]
        a = J @ J.T + 1e-6 * np.eye(size)
        if n % 3 == 0:
            a = np.asfortranarray(a)
        c = cho_factor(a)
        c_ref, lower = scipy_cho_factor(a)
        assert not lower and c.tobytes() == c_ref.tobytes(), n
        for b in (rng.standard_normal(size), rng.standard_normal((size, 1 + n % 7))):
            assert cho_solve(c, b).tobytes() == scipy_cho_solve((c_ref, False), b).tobytes(), n


def test_errors_are_scipys():
    """Not positive definite: LinAlgError; infs or NaNs: ValueError (as scipy)."""
    with pytest.raises(np.linalg.LinAlgError):
        cho_factor(-np.eye(3))
    with pytest.raises(ValueError):
        cho_factor(np.full((3, 3), np.nan))
    with pytest.raises(ValueError):
        cho_solve(np.eye(3), np.array([1.0, np.inf, 0.0]))
