"""Horizontal CoM pattern from a three-mass model, solved by spline collocation.

Walking-pattern step of the planner (paper Sec. II, ref. [26] Buschmann et al. 2007): the CoM
height, the feet and the reference CoP are planned first; the trunk's horizontal motion then
follows from a linear, time-varying, second-order boundary-value problem

    alpha(t) * x''(t) + gamma(t) * x(t) = tau(t),     t in [t_0, t_n],

with position and velocity fixed at both ends. ``x`` is a cubic spline on the knots (C2 at the
interior knots), the ODE holds at the interior knots (the collocation sites), and one banded
(tridiagonal) linear system is solved for all right-hand sides at once (sagittal and lateral
share alpha and gamma).

Public API
----------
- :func:`solve_collocation`: the generic BVP solver, returns a :class:`KnotSpline`.
- :class:`ThreeMassModel`, :func:`solve_three_mass`, :class:`ThreeMassSolution`: trunk plus one
  point mass per leg; ``m_leg = 0`` gives the single point-mass model.
- :func:`natural_end_state`, :func:`trunk_from_com`: boundary-condition helpers.
- :func:`zmp_of_point_masses`: ZMP of a set of point masses, for tests and comparisons.

Units: time in [s], lengths in [m], masses in [kg], accelerations in [m/s^2].
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np
from scipy.linalg import LinAlgError, solve_banded

from planner.exceptions import PlanningError

GRAVITY = 9.81  # [m/s^2]
N_LEGS = 2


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
        _check_knots(knots)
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


def _check_knots(knots: np.ndarray) -> None:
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
    _check_knots(knots)
    n = knots.size - 1
    alpha = _knot_array("alpha", alpha, n + 1)
    gamma = _knot_array("gamma", gamma, n + 1)
    tau = np.asarray(tau, dtype=float)
    if tau.shape[:1] != (n + 1,) or tau.ndim > 2:
        raise PlanningError(f"tau must have shape ({n + 1},) or ({n + 1}, m), got {tau.shape}")
    scalar = tau.ndim == 1
    tau2 = tau.reshape(n + 1, -1)  # (n + 1, m)
    m = tau2.shape[1]
    bc = [
        _bc_array(name, v, m)
        for name, v in (
            ("start_pos", start_pos),
            ("start_vel", start_vel),
            ("end_pos", end_pos),
            ("end_vel", end_vel),
        )
    ]
    x0, v0, xn, vn = bc  # each (m,)

    h = np.diff(knots)  # (n,)
    values = np.empty((n + 1, m))
    second = np.empty((n + 1, m))
    values[0], values[n] = x0, xn

    if n >= 2:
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
            # below turns that into a CollocationError instead of a RuntimeWarning.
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


def _knot_array(name: str, value: np.ndarray, size: int) -> np.ndarray:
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


# --------------------------------------------------------------------------------------------
# Three-mass model
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ThreeMassModel:
    """Trunk (upper body and pelvis) plus one point mass per leg.

    Attributes:
        m_trunk: Trunk mass in [kg], > 0.
        m_leg: Mass of each leg in [kg], >= 0; 0 gives the single point-mass model.
        g: Gravitational acceleration in [m/s^2], > 0.
    """

    m_trunk: float
    m_leg: float
    g: float = GRAVITY

    def __post_init__(self) -> None:
        if not (np.isfinite(self.m_trunk) and self.m_trunk > 0.0):
            raise PlanningError(f"m_trunk must be > 0 kg, got {self.m_trunk!r}")
        if not (np.isfinite(self.m_leg) and self.m_leg >= 0.0):
            raise PlanningError(f"m_leg must be >= 0 kg, got {self.m_leg!r}")
        if not (np.isfinite(self.g) and self.g > 0.0):
            raise PlanningError(f"g must be > 0 m/s^2, got {self.g!r}")

    @property
    def total_mass(self) -> float:
        """Whole-robot mass M = m_trunk + 2 m_leg in [kg]."""
        return self.m_trunk + N_LEGS * self.m_leg

    def point_mass(self) -> ThreeMassModel:
        """The single-mass model with the same total mass (all of it in the trunk)."""
        return dataclasses.replace(self, m_trunk=self.total_mass, m_leg=0.0)


@dataclasses.dataclass(frozen=True)
class ThreeMassSolution:
    """Solved trunk motion and the resulting whole-body CoM.

    Attributes:
        model: The model that was solved.
        trunk: Trunk horizontal position (x, y) in [m], a 2-component :class:`KnotSpline`.
        trunk_height: Trunk height z_t at the knots in [m], shape (n + 1,).
        trunk_height_acc: Trunk vertical acceleration at the knots in [m/s^2], shape (n + 1,).
        cop: Reference CoP at the knots in [m], shape (n + 1, 3).
        leg_pos: Leg mass positions at the knots in [m], shape (n + 1, 2, 3).
        leg_acc: Leg mass accelerations at the knots in [m/s^2], shape (n + 1, 2, 3).
    """

    model: ThreeMassModel
    trunk: KnotSpline
    trunk_height: np.ndarray
    trunk_height_acc: np.ndarray
    cop: np.ndarray
    leg_pos: np.ndarray
    leg_acc: np.ndarray
    _legs_xy: KnotSpline = dataclasses.field(repr=False)

    @property
    def knots(self) -> np.ndarray:
        """Knot times in [s], shape (n + 1,)."""
        return self.trunk.knots

    def trunk_state(self, t: np.ndarray | float) -> Trajectory:
        """Trunk horizontal position/velocity/acceleration at ``t`` [s], each t.shape + (2,)."""
        return self.trunk.evaluate(t)

    def com(
        self,
        t: np.ndarray | float,
        leg_pos: np.ndarray | None = None,
        leg_vel: np.ndarray | None = None,
        leg_acc: np.ndarray | None = None,
    ) -> Trajectory:
        """Whole-body CoM horizontal position/velocity/acceleration at ``t`` [s].

        ``x_c = (m_t x_t + m_l (x_l1 + x_l2)) / M``. The legs' horizontal state at ``t`` may be
        given (shape t.shape + (2, 2) or t.shape + (2, 3); only x and y are used). Whatever is
        not given comes from the piecewise cubic with the knot positions and accelerations
        of the legs (:class:`KnotSpline`): exact at the knots for position and acceleration,
        O(h^2) in between and for the velocity. Returns arrays of shape t.shape + (2,).
        """
        t = np.asarray(t, dtype=float)
        trunk = self.trunk.evaluate(t)
        need_interp = leg_pos is None or leg_vel is None or leg_acc is None
        interp = self._legs_xy.evaluate(t) if need_interp else None
        legs_shape = t.shape + (N_LEGS, 2)

        def legs(given: np.ndarray | None, k: int) -> np.ndarray:
            if given is None:
                return interp[k].reshape(legs_shape)
            arr = np.asarray(given, dtype=float)
            if arr.shape[:-1] != legs_shape[:-1] or arr.shape[-1] not in (2, 3):
                raise PlanningError(
                    f"leg state must have shape {legs_shape[:-1] + (3,)} (or last axis 2), "
                    f"got {arr.shape}"
                )
            return arr[..., :2]

        mt, ml, mtot = self.model.m_trunk, self.model.m_leg, self.model.total_mass
        out = [
            (mt * trunk[k] + ml * legs(given, k).sum(axis=-2)) / mtot
            for k, given in enumerate((leg_pos, leg_vel, leg_acc))
        ]
        return Trajectory(*out)


def trunk_from_com(model: ThreeMassModel, com_xy: np.ndarray, leg_xy: np.ndarray) -> np.ndarray:
    """Trunk horizontal position (or velocity) that gives the CoM ``com_xy``.

    ``x_t = (M x_c - m_l (x_l1 + x_l2)) / m_t``; the same linear map converts velocities.

    Args:
        model: The mass model.
        com_xy: CoM horizontal position [m] (or velocity [m/s]), shape (..., 2).
        leg_xy: Leg horizontal positions (or velocities), shape (..., 2, 2) or (..., 2, 3).

    Returns:
        Trunk horizontal position (or velocity), shape (..., 2).
    """
    com_xy = np.asarray(com_xy, dtype=float)
    leg_xy = np.asarray(leg_xy, dtype=float)[..., :2]
    return (model.total_mass * com_xy - model.m_leg * leg_xy.sum(axis=-2)) / model.m_trunk


def natural_end_state(
    model: ThreeMassModel,
    cop_end: np.ndarray,
    leg_pos_end: np.ndarray,
    leg_vel_end: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """End boundary condition "standing still with the whole CoM above the final CoP".

    Args:
        model: The mass model.
        cop_end: Final reference CoP in [m], shape (2,) or (3,).
        leg_pos_end: Leg mass positions at the end in [m], shape (2, 3) (or (2, 2)).
        leg_vel_end: Leg mass velocities at the end in [m/s], same shape; None for legs at
            rest. The trunk velocity is chosen so that the CoM velocity is zero.

    Returns:
        Trunk horizontal position [m] and velocity [m/s] at the end, each shape (2,).
    """
    cop_xy = np.asarray(cop_end, dtype=float)[:2]
    pos = trunk_from_com(model, cop_xy, leg_pos_end)
    if leg_vel_end is None:
        vel = np.zeros(2)
    else:
        vel = trunk_from_com(model, np.zeros(2), leg_vel_end)
    return pos, vel


def solve_three_mass(
    model: ThreeMassModel,
    knots: np.ndarray,
    cop: np.ndarray,
    com_height: np.ndarray,
    com_height_acc: np.ndarray,
    leg_pos: np.ndarray,
    leg_acc: np.ndarray,
    *,
    start_pos: np.ndarray,
    start_vel: np.ndarray,
    end_pos: np.ndarray,
    end_vel: np.ndarray,
) -> ThreeMassSolution:
    """Trunk horizontal motion for which the three masses' ZMP is the reference CoP.

    Balance about the reference contact point p with zero reference torque, sagittal
    (lateral identical with y):

        sum_k m_k [ (z_k - p_z) xdd_k - (x_k - p_x) (zdd_k + g) ] = 0

    With the trunk height ``z_t = (M z_c - m_l (z_l1 + z_l2)) / m_t`` (likewise zdd_t) this is
    ``alpha xdd_t + gamma x_t = tau`` with ``alpha = m_t (z_t - p_z)``,
    ``gamma = -m_t (zdd_t + g)`` and
    ``tau = -m_t (zdd_t + g) p_x - sum_l m_l [(z_l - p_z) xdd_l - (x_l - p_x)(zdd_l + g)]``,
    solved by :func:`solve_collocation` for x and y together.

    Args:
        model: Masses and gravity.
        knots: Knot times in [s], shape (n + 1,).
        cop: Reference CoP (p_x, p_y, p_z) at the knots in [m], shape (n + 1, 3).
        com_height: Whole-body CoM height z_c at the knots in [m], shape (n + 1,).
        com_height_acc: Its second derivative in [m/s^2], shape (n + 1,).
        leg_pos: Leg mass positions at the knots in [m], shape (n + 1, 2, 3).
        leg_acc: Leg mass accelerations at the knots in [m/s^2], shape (n + 1, 2, 3).
        start_pos, start_vel: Trunk horizontal position [m] and velocity [m/s] at t_0, (2,).
        end_pos, end_vel: The same at t_n, (2,); see :func:`natural_end_state`.

    Returns:
        The trunk spline and everything needed to rebuild the CoM and the ZMP.

    Raises:
        PlanningError: on bad shapes or if the trunk is not above the CoP plane at an interior
            knot (alpha <= 0).
        CollocationError: if the linear system cannot be solved.
    """
    knots = np.asarray(knots, dtype=float)
    _check_knots(knots)
    n1 = knots.size
    cop = np.asarray(cop, dtype=float)
    if cop.shape != (n1, 3):
        raise PlanningError(f"cop must have shape ({n1}, 3), got {cop.shape}")
    z_c = _knot_array("com_height", com_height, n1)
    zdd_c = _knot_array("com_height_acc", com_height_acc, n1)
    leg_pos = np.asarray(leg_pos, dtype=float)
    leg_acc = np.asarray(leg_acc, dtype=float)
    for name, arr in (("leg_pos", leg_pos), ("leg_acc", leg_acc)):
        if arr.shape != (n1, N_LEGS, 3):
            raise PlanningError(f"{name} must have shape ({n1}, {N_LEGS}, 3), got {arr.shape}")

    g = model.g
    mt, ml, mtot = model.m_trunk, model.m_leg, model.total_mass
    p_xy, p_z = cop[:, :2], cop[:, 2]  # (n + 1, 2), (n + 1,)
    z_l, zdd_l = leg_pos[:, :, 2], leg_acc[:, :, 2]  # (n + 1, 2)
    z_t = (mtot * z_c - ml * z_l.sum(axis=1)) / mt  # (n + 1,)
    zdd_t = (mtot * zdd_c - ml * zdd_l.sum(axis=1)) / mt  # (n + 1,)

    alpha = mt * (z_t - p_z)  # (n + 1,)
    gamma = -mt * (zdd_t + g)  # (n + 1,)
    if n1 > 2 and np.any(alpha[1:-1] <= 0.0):
        k = 1 + int(np.argmax(alpha[1:-1] <= 0.0))
        raise PlanningError(
            f"trunk height z_t = {z_t[k]!r} m is not above the CoP height p_z = {p_z[k]!r} m "
            f"at knot {k} (t = {knots[k]!r} s); check com_height and the leg heights"
        )
    # Legs' known moment terms, (n + 1, 2) for x and y.
    leg_terms = (
        (z_l - p_z[:, None])[:, :, None] * leg_acc[:, :, :2]
        - (leg_pos[:, :, :2] - p_xy[:, None, :]) * (zdd_l + g)[:, :, None]
    ).sum(axis=1)
    tau = gamma[:, None] * p_xy - ml * leg_terms  # (n + 1, 2)

    trunk = solve_collocation(knots, alpha, gamma, tau, start_pos, start_vel, end_pos, end_vel)
    legs_xy = KnotSpline.trusted(
        knots,
        np.diff(knots),
        leg_pos[:, :, :2].reshape(n1, 2 * N_LEGS),
        leg_acc[:, :, :2].reshape(n1, 2 * N_LEGS),
    )
    return ThreeMassSolution(
        model=model,
        trunk=trunk,
        trunk_height=z_t,
        trunk_height_acc=zdd_t,
        cop=cop,
        leg_pos=leg_pos,
        leg_acc=leg_acc,
        _legs_xy=legs_xy,
    )


def zmp_of_point_masses(
    pos: np.ndarray, acc: np.ndarray, masses: np.ndarray, p_z: np.ndarray | float
) -> np.ndarray:
    """ZMP of point masses on the horizontal plane z = p_z.

    ``p_x = sum m_k [(zdd_k + g) x_k - (z_k - p_z) xdd_k] / sum m_k (zdd_k + g)``, likewise y.

    Args:
        pos: Mass positions in [m], shape (n, k, 3).
        acc: Mass accelerations in [m/s^2], shape (n, k, 3).
        masses: Masses in [kg], shape (k,).
        p_z: Height of the contact plane in [m], scalar or shape (n,).

    Returns:
        ZMP (p_x, p_y) in [m], shape (n, 2).
    """
    pos = np.asarray(pos, dtype=float)
    acc = np.asarray(acc, dtype=float)
    masses = np.asarray(masses, dtype=float)
    if pos.ndim != 3 or pos.shape[2] != 3 or acc.shape != pos.shape:
        raise PlanningError(
            f"pos and acc must have the same shape (n, k, 3), got {pos.shape} and {acc.shape}"
        )
    if masses.shape != pos.shape[1:2]:
        raise PlanningError(f"masses must have shape ({pos.shape[1]},), got {masses.shape}")
    p_z = np.broadcast_to(np.asarray(p_z, dtype=float), pos.shape[:1])  # (n,)
    w = masses * (acc[:, :, 2] + GRAVITY)  # (n, k)
    lever = masses * (pos[:, :, 2] - p_z[:, None])  # (n, k)
    num = (w[:, :, None] * pos[:, :, :2] - lever[:, :, None] * acc[:, :, :2]).sum(axis=1)
    den = w.sum(axis=1)  # (n,)
    if np.any(den <= 0.0):
        raise PlanningError("total vertical force is not positive; the ZMP is undefined")
    return num / den[:, None]


# --------------------------------------------------------------------------------------------
# Benchmark: python -m planner.com_collocation
# --------------------------------------------------------------------------------------------


def _benchmark(repeats: int = 2000) -> None:
    import timeit

    horizon, dt = 2.5, 0.02
    knots = np.linspace(0.0, horizon, int(round(horizon / dt)) + 1)  # (126,)
    n1 = knots.size
    model = ThreeMassModel(m_trunk=45.0, m_leg=7.5)
    phase = 2.0 * np.pi * knots / 0.8
    cop = np.stack([0.35 * knots, 0.08 * np.sign(np.sin(phase / 2)), np.zeros(n1)], axis=1)
    z_c = 0.9 + 0.01 * np.cos(phase)
    zdd_c = -0.01 * (2.0 * np.pi / 0.8) ** 2 * np.cos(phase)
    leg_pos = np.zeros((n1, 2, 3))
    leg_pos[:, :, 0] = 0.35 * knots[:, None]
    leg_pos[:, 0, 1], leg_pos[:, 1, 1] = 0.1, -0.1
    leg_pos[:, :, 2] = 0.45
    leg_acc = np.zeros((n1, 2, 3))
    start = trunk_from_com(model, cop[0, :2], leg_pos[0]), np.zeros(2)
    end = natural_end_state(model, cop[-1], leg_pos[-1])

    def run() -> ThreeMassSolution:
        return solve_three_mass(
            model,
            knots,
            cop,
            z_c,
            zdd_c,
            leg_pos,
            leg_acc,
            start_pos=start[0],
            start_vel=start[1],
            end_pos=end[0],
            end_vel=end[1],
        )

    run()
    times = np.array(timeit.repeat(run, number=1, repeat=repeats))
    print(
        f"solve_three_mass, {n1} knots ({horizon} s, {dt * 1e3:.0f} ms): "
        f"median {np.median(times) * 1e6:.0f} us, p99 {np.percentile(times, 99) * 1e6:.0f} us"
    )
    sol = run()
    t_eval = np.linspace(0.0, horizon, 2501)
    times = np.array(timeit.repeat(lambda: sol.com(t_eval), number=1, repeat=repeats // 4))
    print(f"ThreeMassSolution.com at {t_eval.size} times: median {np.median(times) * 1e6:.0f} us")


if __name__ == "__main__":
    _benchmark()
