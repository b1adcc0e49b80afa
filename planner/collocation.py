"""Cubic-spline collocation of a linear second-order boundary-value problem.

    alpha(t) * x''(t) + gamma(t) * x(t) = tau(t),     t in [t_0, t_n],

with position and velocity fixed at both ends. ``x`` is a cubic spline on the knots (C2 at the
interior knots, :class:`KnotSpline`), the ODE holds at the interior knots (the collocation
sites), and one banded (tridiagonal) linear system is solved for all right-hand sides at
once (:func:`solve_collocation`). The three-mass CoM pattern
(:mod:`planner.com_collocation`) is its user.

Units: time in [s], lengths in [m].
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.linalg import LinAlgError, solve_banded

from planner.exceptions import PlanningError


class CollocationError(PlanningError, RuntimeError):
    """The collocation system could not be solved (singular or non-finite).

    Carries the knots and the ODE coefficients so that a caller can investigate.
    """

    def __init__(self, message: str, knots: np.ndarray, alpha: np.ndarray, gamma: np.ndarray):
        super().__init__(message)
        self.knots = knots
        self.alpha = alpha
        self.gamma = gamma


class Trajectory(NamedTuple):
    """Position, velocity and acceleration sampled at some times.

    Each array has shape ``t.shape + component_shape``.
    """

    pos: np.ndarray  # [m]
    vel: np.ndarray  # [m/s]
    acc: np.ndarray  # [m/s^2]


# --------------------------------------------------------------------------------------------
# Cubic spline in knot values and second derivatives
# --------------------------------------------------------------------------------------------


class KnotSpline:
    """Piecewise cubic given by its values and second derivatives at the knots.

    On segment ``i`` with ``h = t_{i+1} - t_i``, ``A = (t_{i+1} - t) / h``, ``B = 1 - A``:

        x(t)   = A x_i + B x_{i+1} + ((A^3 - A) M_i + (B^3 - B) M_{i+1}) h^2 / 6
        x''(t) = A M_i + B M_{i+1}

    so position and acceleration are continuous by construction (C0, C2); the first derivative
    is continuous only if the knot data satisfy the usual spline equations, which
    :func:`solve_collocation` enforces. Used unchanged as an interpolant of sampled
    (position, acceleration) data, e.g. of the legs' known motion.

    Args:
        knots: Strictly increasing knot times in [s], shape (n + 1,), n >= 1.
        values: Knot values, shape (n + 1,) or (n + 1, m).
        second_derivatives: Knot second derivatives, same shape as ``values``.
    """

    @classmethod
    def trusted(
        cls, knots: np.ndarray, h: np.ndarray, values: np.ndarray, second: np.ndarray
    ) -> KnotSpline:
        """A spline from already validated float arrays (no checks, for the collocation's
        own results): ``h`` the knot spacings [s], the rest as in the constructor."""
        self = cls.__new__(cls)
        self._scalar = values.ndim == 1
        self.knots = knots
        self.values = values.reshape(knots.size, -1)
        self.second_derivatives = second.reshape(knots.size, -1)
        self._h = h
        return self

    def __init__(self, knots: np.ndarray, values: np.ndarray, second_derivatives: np.ndarray):
        knots = np.asarray(knots, dtype=float)
        values = np.asarray(values, dtype=float)
        second_derivatives = np.asarray(second_derivatives, dtype=float)
        check_knots(knots)
        if values.shape[:1] != knots.shape or values.ndim > 2:
            raise PlanningError(
                f"values must have shape ({knots.size},) or ({knots.size}, m), got {values.shape}"
            )
        if second_derivatives.shape != values.shape:
            raise PlanningError(
                f"second_derivatives shape {second_derivatives.shape} differs from values "
                f"shape {values.shape}"
            )
        self._scalar = values.ndim == 1
        self.knots = knots  # (n + 1,)
        self.values = values.reshape(knots.size, -1)  # (n + 1, m)
        self.second_derivatives = second_derivatives.reshape(knots.size, -1)  # (n + 1, m)
        self._h = np.diff(knots)  # (n,)

    @property
    def n_segments(self) -> int:
        return self._h.size

    @property
    def n_components(self) -> int:
        return self.values.shape[1]

    def _out(self, arr: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        return arr.reshape(shape) if self._scalar else arr.reshape(shape + (self.n_components,))

    def evaluate(self, t: np.ndarray | float) -> Trajectory:
        """Position, velocity and acceleration at times ``t`` in [s] (any shape).

        Returns arrays of shape ``t.shape`` (scalar-valued spline) or ``t.shape + (m,)``.
        At a knot the segment to its right is used (the left one at ``t_n``). Raises
        PlanningError for times outside ``[t_0, t_n]``.
        """
        t = np.asarray(t, dtype=float)
        shape = t.shape
        tf = t.reshape(-1)  # (s,)
        i = self._segment(tf)  # (s,)
        h = self._h[i][:, None]  # (s, 1)
        b = (tf - self.knots[i])[:, None] / h  # (s, 1)
        a = 1.0 - b
        x0, x1 = self.values[i], self.values[i + 1]  # (s, m)
        m0, m1 = self.second_derivatives[i], self.second_derivatives[i + 1]  # (s, m)
        pos = a * x0 + b * x1 + ((a**3 - a) * m0 + (b**3 - b) * m1) * (h * h / 6.0)
        vel = (x1 - x0) / h + ((3.0 * b * b - 1.0) * m1 - (3.0 * a * a - 1.0) * m0) * (h / 6.0)
        acc = a * m0 + b * m1
        return Trajectory(self._out(pos, shape), self._out(vel, shape), self._out(acc, shape))

    def position(self, t: np.ndarray | float) -> np.ndarray:
        """Position at ``t`` [s]; see :meth:`evaluate` for shapes."""
        return self.evaluate(t).pos

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Velocity at ``t`` [s]; see :meth:`evaluate` for shapes."""
        return self.evaluate(t).vel

    def acceleration(self, t: np.ndarray | float) -> np.ndarray:
        """Acceleration at ``t`` [s]; see :meth:`evaluate` for shapes."""
        return self.evaluate(t).acc

    def knot_values(self) -> np.ndarray:
        """Values at the knots, shape (n + 1,) or (n + 1, m)."""
        return self._out(self.values, (self.knots.size,))

    def knot_second_derivatives(self) -> np.ndarray:
        """Second derivatives at the knots, shape (n + 1,) or (n + 1, m)."""
        return self._out(self.second_derivatives, (self.knots.size,))

    def knot_velocities(self) -> np.ndarray:
        """First derivatives at the knots (right-sided, left-sided at ``t_n``)."""
        return self.evaluate(self.knots).vel

    def _segment(self, tf: np.ndarray) -> np.ndarray:
        t0, tn = self.knots[0], self.knots[-1]
        tol = 1e-12 * max(1.0, abs(t0), abs(tn))
        if tf.size and (tf.min() < t0 - tol or tf.max() > tn + tol):
            bad = tf[(tf < t0 - tol) | (tf > tn + tol)]
            raise PlanningError(
                f"time {bad[0]!r} s is outside the spline's range [{t0!r}, {tn!r}] s "
                f"({bad.size} of {tf.size} samples outside)"
            )
        i = np.searchsorted(self.knots, tf, side="right") - 1
        return np.clip(i, 0, self.n_segments - 1)


def check_knots(knots: np.ndarray) -> None:
    """Knot times [s] (n + 1,): 1-D, at least 2, finite, strictly increasing.

    Raises:
        PlanningError: otherwise.
    """
    if knots.ndim != 1 or knots.size < 2:
        raise PlanningError(f"knots must be a 1-D array with at least 2 entries, got {knots.shape}")
    if not np.all(np.isfinite(knots)):
        raise PlanningError("knots must be finite")
    h = np.diff(knots)
    if np.any(h <= 0.0):
        k = int(np.argmax(h <= 0.0))
        raise PlanningError(
            f"knots must be strictly increasing; knots[{k}] = {knots[k]!r} s, "
            f"knots[{k + 1}] = {knots[k + 1]!r} s"
        )


# --------------------------------------------------------------------------------------------
# Generic collocation solver
# --------------------------------------------------------------------------------------------


def solve_collocation(
    knots: np.ndarray,
    alpha: np.ndarray,
    gamma: np.ndarray,
    tau: np.ndarray,
    start_pos: np.ndarray | float,
    start_vel: np.ndarray | float,
    end_pos: np.ndarray | float,
    end_vel: np.ndarray | float,
) -> KnotSpline:
    """Solve ``alpha x'' + gamma x = tau`` on the knots by cubic-spline collocation.

    x is a cubic spline, C2 at the interior knots; the ODE holds at the interior knots, and
    x(t_0), x'(t_0), x(t_n), x'(t_n) are prescribed. (4n coefficients = 3(n - 1) continuity
    + (n - 1) collocation + 4 boundary conditions.) Between the sites and at the two ends the
    ODE holds only approximately: the error against the exact solution is O(h^2).

    Parametrisation (why this one): the spline is stored as knot values x_i and second
    derivatives M_i. C0 and C2 then hold by construction; collocation gives
    ``M_i = (tau_i - gamma_i x_i) / alpha_i`` at every interior knot; the velocity conditions
    give M_0 and M_n in terms of x_0, x_1, M_1 (resp. x_n, x_{n-1}, M_{n-1}). Substituting both
    into the C1 conditions leaves a *tridiagonal* system for the n - 1 interior values only,
    solved with LAPACK ``gtsv`` (partial pivoting) through ``scipy.linalg.solve_banded`` for
    all right-hand sides at once. For the pendulum case (gamma / alpha < 0) and
    h^2 |gamma / alpha| < 6 the matrix is strictly diagonally dominant.

    Args:
        knots: Knot times t_0 < ... < t_n in [s], shape (n + 1,), non-uniform allowed.
        alpha: ODE coefficient at the knots, shape (n + 1,); must be non-zero at interior
            knots. Values at t_0 and t_n are not used.
        gamma: ODE coefficient at the knots, shape (n + 1,); end values not used.
        tau: Right-hand sides at the knots, shape (n + 1,) or (n + 1, m); end values not used.
        start_pos, start_vel, end_pos, end_vel: Boundary values, scalar or shape (m,).

    Returns:
        The spline x(t); scalar-valued if ``tau`` is 1-D, else with m components.

    Raises:
        PlanningError: on bad shapes, non-increasing knots or alpha = 0 at an interior knot.
        CollocationError: if the linear system is singular or gives non-finite values.
    """
    knots = np.asarray(knots, dtype=float)
    check_knots(knots)
    n = knots.size - 1
    alpha = knot_array("alpha", alpha, n + 1)
    gamma = knot_array("gamma", gamma, n + 1)
    tau = np.asarray(tau, dtype=float)
    if tau.shape[:1] != (n + 1,) or tau.ndim > 2:
        raise PlanningError(f"tau must have shape ({n + 1},) or ({n + 1}, m), got {tau.shape}")
    scalar = tau.ndim == 1
    tau2 = tau.reshape(n + 1, -1)  # (n + 1, m)
    m = tau2.shape[1]
    ends = (("start_pos", start_pos), ("start_vel", start_vel), ("end_pos", end_pos))
    x0, v0, xn, vn = (_bc_array(name, v, m) for name, v in (*ends, ("end_vel", end_vel)))
    h = np.diff(knots)  # (n,)
    values = np.empty((n + 1, m))
    second = np.empty((n + 1, m))
    values[0], values[n] = x0, xn
    if n >= 2:
        _solve_interior(knots, h, alpha, gamma, tau2, (x0, v0, xn, vn), values, second)
    else:
        # A single segment: the cubic Hermite interpolant of the four boundary values.
        h0 = h[0]
        s = (xn - x0) / h0
        second[0] = (2.0 / h0) * (3.0 * s - 2.0 * v0 - vn)
        second[1] = (2.0 / h0) * (2.0 * vn + v0 - 3.0 * s)
    if not (np.all(np.isfinite(values)) and np.all(np.isfinite(second))):
        raise CollocationError(
            "collocation solution is not finite (singular or badly scaled system)",
            knots,
            alpha,
            gamma,
        )
    if scalar:
        return KnotSpline.trusted(knots, h, values[:, 0], second[:, 0])
    return KnotSpline.trusted(knots, h, values, second)


def _solve_interior(knots, h, alpha, gamma, tau2, ends, values, second) -> None:
    """The tridiagonal system of :func:`solve_collocation` for n >= 2 segments: fills the
    interior ``values`` and all ``second`` derivatives (n + 1, m) in place; ``ends`` are the
    boundary values (x0, v0, xn, vn), each (m,)."""
    n = knots.size - 1
    m = tau2.shape[1]
    x0, v0, xn, vn = ends
    a_int = alpha[1:n]  # (n - 1,)
    if np.any(a_int == 0.0) or not np.all(np.isfinite(a_int)):
        k = 1 + int(np.argmax((a_int == 0.0) | ~np.isfinite(a_int)))
        raise PlanningError(
            f"alpha must be finite and non-zero at interior knots; alpha[{k}] = "
            f"{alpha[k]!r} at t = {knots[k]!r} s"
        )
    c = gamma[1:n] / a_int  # (n - 1,)   M_i = d_i - c_i x_i
    d = tau2[1:n] / a_int[:, None]  # (n - 1, m)
    hl, hr = h[:-1], h[1:]  # (n - 1,) left and right segment lengths of knot i
    # C1 row i: ml M_{i-1} + mc M_i + mr M_{i+1} + xl x_{i-1} + xc x_i + xr x_{i+1} = r_i
    ml, mc, mr = hl / 6.0, (hl + hr) / 3.0, hr / 6.0
    xl, xc, xr = -1.0 / hl, 1.0 / hl + 1.0 / hr, -1.0 / hr
    rhs = np.zeros((n - 1, m))
    # Eliminate M_0 = 3/h0 ((x_1 - x_0)/h0 - v_0) - M_1 / 2 from the first row ...
    h0, hn = h[0], h[-1]
    mc[0] -= h0 / 12.0
    xc[0] += 0.5 / h0
    x0_coef = xl[0] - 0.5 / h0
    rhs[0] += 0.5 * v0
    # ... and M_n = 3/hn (v_n - (x_n - x_{n-1})/hn) - M_{n-1} / 2 from the last one.
    mc[-1] -= hn / 12.0
    xc[-1] += 0.5 / hn
    xn_coef = xr[-1] - 0.5 / hn
    rhs[-1] -= 0.5 * vn
    rhs[0] -= x0_coef * x0
    rhs[-1] -= xn_coef * xn
    # Substitute the collocation conditions M_i = d_i - c_i x_i (interior knots).
    ml[0] = 0.0
    mr[-1] = 0.0
    ab = np.zeros((3, n - 1))  # banded storage for solve_banded((1, 1), ...)
    ab[0, 1:] = xr[:-1] - mr[:-1] * c[1:]  # upper: coefficient of x_{i+1}
    ab[1] = xc - mc * c  # diagonal
    ab[2, :-1] = xl[1:] - ml[1:] * c[:-1]  # lower: coefficient of x_{i-1}
    rhs -= mc[:, None] * d
    rhs[1:] -= ml[1:, None] * d[:-1]
    rhs[:-1] -= mr[:-1, None] * d[1:]
    try:
        # A zero pivot of the 1x1 special case divides by zero; the finiteness check
        # of the caller turns that into a CollocationError instead of a RuntimeWarning.
        with np.errstate(divide="ignore", invalid="ignore"):
            x_int = solve_banded((1, 1), ab, rhs, check_finite=False)  # (n - 1, m)
    except (LinAlgError, ValueError) as err:
        raise CollocationError(
            f"collocation system ({n - 1} interior knots) could not be solved: {err}",
            knots,
            alpha,
            gamma,
        ) from err
    values[1:n] = x_int
    second[1:n] = d - c[:, None] * x_int
    # Back-substitute the two end second derivatives.
    second[0] = (3.0 / h0) * ((values[1] - x0) / h0 - v0) - 0.5 * second[1]
    second[n] = (3.0 / hn) * (vn - (xn - values[n - 1]) / hn) - 0.5 * second[n - 1]


def knot_array(name: str, value: np.ndarray, size: int) -> np.ndarray:
    """``value`` as a float array of shape (size,) (a value per knot).

    Raises:
        PlanningError: another shape (the message names ``name``).
    """
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise PlanningError(f"{name} must have shape ({size},), got {arr.shape}")
    return arr


def _bc_array(name: str, value: np.ndarray | float, m: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(m, float(arr))
    if arr.shape != (m,):
        raise PlanningError(f"{name} must be a scalar or have shape ({m},), got {arr.shape}")
    return arr


__all__ = [
    "CollocationError",
    "KnotSpline",
    "Trajectory",
    "check_knots",
    "knot_array",
    "solve_collocation",
]
