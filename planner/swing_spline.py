"""Cubic swing-foot splines through control points (Hildebrandt et al. 2016, Sec. III-C).

The swing trajectory of one axis is a spline x(t) of N cubic segments on the knots
t_0 < t_1 < ... < t_N (paper eqs. (7)-(8)) with

* x(t_0) = s_0, x(t_N) = s_N and zero velocity and acceleration at both ends,
* continuity of position, velocity and acceleration at the N - 1 interior knots,
* n_c position constraints x(t_cj) = c_j ("control points", the paper's n_F,opt = 3).

These conditions leave N - 3 - n_c free parameters per axis (one for the default N = 7,
n_c = 3). The paper does not say how it fixes them; here they are fixed by the rule

    minimise  integral_{t_0}^{t_N} xdd(t)^2 dt,

i.e. the spline is the smoothest (least squared acceleration) curve that meets all
conditions. Every condition is linear in the inputs v = [s_0, s_N, c_1, ..., c_nc], so the
spline coefficients are a fixed linear map of v, computed once from the KKT system of this
equality-constrained least-squares problem. That map is independent of the swing duration T
because knots and control points are given as fractions of a unit swing tau = t / T.

Coefficient convention: segment k (k = 0..N-1, on [tau_k, tau_{k+1}] of the unit swing) is
``a_k u^3 + b_k u^2 + c_k u + d_k`` with the local unit-swing time u = tau - tau_k in [0, h_k],
h_k = tau_{k+1} - tau_k (dimensionless). Row 4k + i of the coefficient map holds
[a, b, c, d][i] of segment k. In real time t = T tau: dx/dt = (dx/du) / T and
d2x/dt2 = (d2x/du2) / T^2.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from planner.exceptions import PlanningError

DEFAULT_KNOT_FRACTIONS = tuple(k / 7.0 for k in range(8))
DEFAULT_CONTROL_FRACTIONS = (0.25, 0.5, 0.75)

# Horizontal step length [m] below which the step direction falls back to the touch-down yaw.
MIN_HORIZONTAL_STEP_M = 1e-6


class SplineBasis(NamedTuple):
    """Basis matrices of a spline at fixed sample times, each (n_samples, 2 + n_control).

    ``pos = pos_basis @ values`` [value unit], ``vel = vel_basis @ values`` [unit/s],
    ``acc = acc_basis @ values`` [unit/s^2] with ``values = [s0, sN, c1, ..., c_nc]``.
    """

    pos_basis: np.ndarray
    vel_basis: np.ndarray
    acc_basis: np.ndarray


class SplineSample(NamedTuple):
    """Spline position [unit], velocity [unit/s] and acceleration [unit/s^2] at sample times.

    Each array is (n_samples, n_axes), or (n_samples,) for one-dimensional values.
    """

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


class CubicSwingSpline:
    """Cubic spline with fixed timing through boundary values and control points.

    Knots and control points are fractions of a unit swing; the linear map from the inputs
    ``[s0, sN, c1, ..., c_nc]`` to the spline coefficients is precomputed once, so evaluation
    for any swing duration is a few matrix products.

    Free parameters left after the boundary, continuity and control-point conditions
    (N - 3 - n_c per axis) are fixed by minimising the integral of the squared acceleration
    over the swing (smoothest curve through the control points).

    Args:
        knot_fractions: Knots tau_0 = 0 < tau_1 < ... < tau_N = 1 of the unit swing,
            (N + 1,) dimensionless. Default: N = 7 uniform knots tau_k = k / 7.
        control_fractions: Strictly increasing times of the control points in (0, 1),
            (n_c,) dimensionless, n_c <= N - 3. Default: (0.25, 0.5, 0.75).

    Raises:
        PlanningError: Bad knots or control times, or control points that the spline cannot
            pass through for every choice of values (singular constraint system).
    """

    def __init__(
        self,
        knot_fractions=DEFAULT_KNOT_FRACTIONS,
        control_fractions=DEFAULT_CONTROL_FRACTIONS,
    ) -> None:
        knots = np.asarray(knot_fractions, dtype=float)
        controls = np.asarray(control_fractions, dtype=float)
        if knots.ndim != 1 or knots.size < 2 or not np.all(np.isfinite(knots)):
            raise PlanningError(
                f"knot_fractions must be a finite 1-D sequence of at least 2 values, "
                f"got {knot_fractions!r}"
            )
        if knots[0] != 0.0 or knots[-1] != 1.0 or np.any(np.diff(knots) <= 0.0):
            raise PlanningError(
                f"knot_fractions must increase strictly from 0.0 to 1.0, got {knots.tolist()}"
            )
        n_segments = knots.size - 1
        if controls.ndim != 1 or not np.all(np.isfinite(controls)):
            raise PlanningError(
                f"control_fractions must be a finite 1-D sequence, got {control_fractions!r}"
            )
        if np.any(controls <= 0.0) or np.any(controls >= 1.0) or np.any(np.diff(controls) <= 0):
            raise PlanningError(
                f"control_fractions must increase strictly inside (0, 1), got {controls.tolist()}"
            )
        if controls.size > n_segments - 3:
            raise PlanningError(
                f"{controls.size} control points need at least {controls.size + 3} segments "
                f"(N - 3 free parameters per axis), got N = {n_segments}"
            )

        self._knots = _read_only(knots.copy())
        self._controls = _read_only(controls.copy())
        self._n_segments = n_segments
        self._n_values = 2 + controls.size

        a_matrix, e_matrix = self._build_constraints()
        q_matrix = self._build_acc_gram()
        n_coef = 4 * n_segments
        singular_values = np.linalg.svd(a_matrix, compute_uv=False)
        if singular_values[-1] < 1e-10 * singular_values[0]:
            raise PlanningError(
                "the control points at fractions "
                f"{controls.tolist()} cannot be met by a spline on knots {knots.tolist()} "
                "(constraint matrix is rank deficient); move the control points apart "
                "or add knots"
            )
        n_con = a_matrix.shape[0]
        kkt = np.zeros((n_coef + n_con, n_coef + n_con))
        kkt[:n_coef, :n_coef] = q_matrix
        kkt[:n_coef, n_coef:] = a_matrix.T
        kkt[n_coef:, :n_coef] = a_matrix
        rhs = np.zeros((n_coef + n_con, self._n_values))
        rhs[n_coef:] = e_matrix
        solution = np.linalg.solve(kkt, rhs)

        self._coef_map = _read_only(solution[:n_coef].copy())  # (4N, 2 + n_c)
        self._coef_map_3d = self._coef_map.reshape(n_segments, 4, self._n_values)
        self._constraint_matrix = _read_only(a_matrix)  # (n_con, 4N)
        self._constraint_rhs_map = _read_only(e_matrix)  # (n_con, 2 + n_c)
        self._acc_gram = _read_only(q_matrix)  # (4N, 4N)

    # ------------------------------------------------------------------ construction
    def _segment_of(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and local unit-swing time u of unit-swing times tau in [0, 1]."""
        seg = np.searchsorted(self._knots, tau, side="right") - 1
        seg = np.clip(seg, 0, self._n_segments - 1)
        return seg, tau - self._knots[seg]

    def _build_constraints(self) -> tuple[np.ndarray, np.ndarray]:
        n_seg = self._n_segments
        h = np.diff(self._knots)

        def pos_row(u):
            return np.array([u**3, u**2, u, 1.0])

        def vel_row(u):
            return np.array([3.0 * u**2, 2.0 * u, 1.0, 0.0])

        def acc_row(u):
            return np.array([6.0 * u, 2.0, 0.0, 0.0])

        rows, rhs = [], []

        def add(entries, value_column=None):
            row = np.zeros(4 * n_seg)
            for seg, coeffs in entries:
                row[4 * seg : 4 * seg + 4] += coeffs
            rhs_row = np.zeros(self._n_values)
            if value_column is not None:
                rhs_row[value_column] = 1.0
            rows.append(row)
            rhs.append(rhs_row)

        # Boundary conditions: position s0 / sN, zero velocity and acceleration.
        add([(0, pos_row(0.0))], value_column=0)
        add([(0, vel_row(0.0))])
        add([(0, acc_row(0.0))])
        last = n_seg - 1
        add([(last, pos_row(h[last]))], value_column=1)
        add([(last, vel_row(h[last]))])
        add([(last, acc_row(h[last]))])
        # C2 continuity at interior knots.
        for k in range(1, n_seg):
            for row_fn in (pos_row, vel_row, acc_row):
                add([(k - 1, row_fn(h[k - 1])), (k, -row_fn(0.0))])
        # Control points.
        segs, us = self._segment_of(self._controls)
        for j, (seg, u) in enumerate(zip(segs, us, strict=True)):
            add([(int(seg), pos_row(float(u)))], value_column=2 + j)
        return np.array(rows), np.array(rhs)

    def _build_acc_gram(self) -> np.ndarray:
        """Q with integral_0^1 (d2x/dtau2)^2 dtau = coef^T Q coef on the unit swing."""
        n_seg = self._n_segments
        q_matrix = np.zeros((4 * n_seg, 4 * n_seg))
        for k, h in enumerate(np.diff(self._knots)):
            # acc = 6 a u + 2 b  ->  int_0^h acc^2 du = 12 h^3 a^2 + 12 h^2 a b + 4 h b^2.
            q_matrix[4 * k : 4 * k + 2, 4 * k : 4 * k + 2] = [
                [12.0 * h**3, 6.0 * h**2],
                [6.0 * h**2, 4.0 * h],
            ]
        return q_matrix

    # ------------------------------------------------------------------ properties
    @property
    def knot_fractions(self) -> np.ndarray:
        """Knots of the unit swing, (N + 1,) dimensionless (read-only)."""
        return self._knots

    @property
    def control_fractions(self) -> np.ndarray:
        """Control-point times of the unit swing, (n_c,) dimensionless (read-only)."""
        return self._controls

    @property
    def n_segments(self) -> int:
        """Number N of cubic segments."""
        return self._n_segments

    @property
    def n_values(self) -> int:
        """Number of inputs per axis, 2 + n_c: [s0, sN, c1, ..., c_nc]."""
        return self._n_values

    @property
    def coefficient_map(self) -> np.ndarray:
        """M, (4N, 2 + n_c): coefficients = M @ [s0, sN, c1, ..., c_nc] (read-only).

        Since the spline is linear in its inputs this is also d(coefficients)/d(values).
        Row 4k + i is coefficient [a, b, c, d][i] of segment k in the local unit-swing time
        (see module docstring); it does not depend on the swing duration.
        """
        return self._coef_map

    @property
    def constraint_matrix(self) -> np.ndarray:
        """A, (n_con, 4N): the boundary, continuity and control-point conditions A coef = E v."""
        return self._constraint_matrix

    @property
    def constraint_rhs_map(self) -> np.ndarray:
        """E, (n_con, 2 + n_c): right-hand side of the conditions A coef = E v."""
        return self._constraint_rhs_map

    @property
    def acc_gram_matrix(self) -> np.ndarray:
        """Q, (4N, 4N): integral over the unit swing of (d2x/dtau2)^2 = coef^T Q coef."""
        return self._acc_gram

    # ------------------------------------------------------------------ evaluation
    def coefficients(self, values) -> np.ndarray:
        """Spline coefficients (N, 4, n_axes) [or (N, 4)] of ``values`` (2 + n_c[, n_axes])."""
        values = np.asarray(values, dtype=float)
        coef = self._coef_map @ values
        return coef.reshape((self._n_segments, 4) + values.shape[1:])

    def unit_basis(self, tau) -> SplineBasis:
        """Basis matrices in unit-swing time tau (clipped to [0, 1]), each (len(tau), 2 + n_c).

        Derivatives are with respect to tau; divide by T (velocity) and T^2 (acceleration)
        for a swing of duration T [s].
        """
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        if tau.ndim != 1 or not np.all(np.isfinite(tau)):
            raise PlanningError(f"sample times must be a finite 1-D array, got shape {tau.shape}")
        tau = np.clip(tau, 0.0, 1.0)
        seg, u = self._segment_of(tau)
        ones, zeros = np.ones_like(u), np.zeros_like(u)
        u2 = u * u
        coef = self._coef_map_3d[seg]  # (n, 4, 2 + n_c)
        pos_pow = np.stack([u2 * u, u2, u, ones], axis=1)  # (n, 4)
        vel_pow = np.stack([3.0 * u2, 2.0 * u, ones, zeros], axis=1)
        acc_pow = np.stack([6.0 * u, 2.0 * ones, zeros, zeros], axis=1)
        return SplineBasis(
            np.einsum("ni,nij->nj", pos_pow, coef),
            np.einsum("ni,nij->nj", vel_pow, coef),
            np.einsum("ni,nij->nj", acc_pow, coef),
        )

    def basis(self, swing_time_s: float, t_s) -> SplineBasis:
        """Basis matrices at times ``t_s`` [s] of a swing of duration ``swing_time_s`` [s].

        Times outside [0, swing_time_s] are clipped. Each matrix is (len(t_s), 2 + n_c), so
        that ``pos = pos_basis @ values`` etc. Precompute this for a fixed time grid.
        """
        swing_time_s = _check_duration(swing_time_s)
        unit = self.unit_basis(np.asarray(t_s, dtype=float) / swing_time_s)
        return SplineBasis(
            unit.pos_basis,
            unit.vel_basis / swing_time_s,
            unit.acc_basis / swing_time_s**2,
        )

    def evaluate(self, swing_time_s: float, values, t_s) -> SplineSample:
        """Position, velocity and acceleration at times ``t_s`` [s] (clipped to [0, T]).

        Args:
            swing_time_s: Swing duration T in [s], > 0.
            values: (2 + n_c, n_axes) or (2 + n_c,): [s0, sN, c1, ..., c_nc] per axis.
            t_s: Sample times in [s] measured from the swing start.

        Returns:
            SplineSample with arrays (len(t_s), n_axes) [or (len(t_s),)].
        """
        values = self._check_values(values)
        basis = self.basis(swing_time_s, t_s)
        return SplineSample(
            basis.pos_basis @ values, basis.vel_basis @ values, basis.acc_basis @ values
        )

    def acc_squared_integral(self, swing_time_s: float, values) -> np.ndarray:
        """Integral over [0, T] of the squared acceleration per axis, in [unit^2 / s^3]."""
        swing_time_s = _check_duration(swing_time_s)
        values = self._check_values(values)
        coef = self._coef_map @ values
        return np.einsum("i...,ij,j...->...", coef, self._acc_gram, coef) / swing_time_s**3

    def _check_values(self, values) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        if values.ndim not in (1, 2) or values.shape[0] != self._n_values:
            raise PlanningError(
                f"values must have shape ({self._n_values},) or ({self._n_values}, n_axes) "
                f"= [s0, sN, c1..c{self._n_values - 2}], got shape {values.shape}"
            )
        return values


def _check_duration(swing_time_s: float) -> float:
    swing_time_s = float(swing_time_s)
    if not np.isfinite(swing_time_s) or swing_time_s <= 0.0:
        raise PlanningError(f"swing duration must be finite and > 0 s, got {swing_time_s!r}")
    return swing_time_s


DEFAULT_SWING_SPLINE = CubicSwingSpline()
"""Shared spline with the default timing (N = 7 uniform knots, controls at 0.25/0.5/0.75)."""


class SwingFootState(NamedTuple):
    """Swing-foot trajectory samples in the world frame.

    pos_world_m (n, 3) [m], vel_world_mps (n, 3) [m/s], acc_world_mps2 (n, 3) [m/s^2],
    yaw_rad (n,) [rad], yaw_rate_radps (n,) [rad/s], yaw_acc_radps2 (n,) [rad/s^2].
    """

    pos_world_m: np.ndarray
    vel_world_mps: np.ndarray
    acc_world_mps2: np.ndarray
    yaw_rad: np.ndarray
    yaw_rate_radps: np.ndarray
    yaw_acc_radps2: np.ndarray


def _wrap_angle(angle_rad: float) -> float:
    return float((angle_rad + np.pi) % (2.0 * np.pi) - np.pi)


def _pose4(pose, name: str) -> np.ndarray:
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (4,) or not np.all(np.isfinite(pose)):
        raise PlanningError(f"{name} must be a finite (x_m, y_m, z_m, yaw_rad), got {pose!r}")
    return pose


def _offsets3(offsets, name: str) -> np.ndarray:
    offsets = np.asarray(offsets, dtype=float)
    if offsets.shape != (3,):
        raise PlanningError(f"{name} must have shape (3,), got shape {offsets.shape}")
    return offsets


class SwingFootTrajectory:
    """Swing-foot path of one step on a fixed time grid, parametrised by six offsets.

    Positions: each world axis is a :class:`CubicSwingSpline` from the lift-off to the
    touch-down position. Control point j (at unit-swing time tau_j) is

        p0 + tau_j (p1 - p0) + dz_j e_z + dy_j e_sag,

    i.e. a point of the straight 3-D line from lift-off p0 to touch-down p1, raised by dz_j
    [m] along the world vertical e_z and moved by dy_j [m] along the step's horizontal
    direction e_sag (unit vector of p1 - p0 projected on the floor; the touch-down yaw
    direction if the step is shorter than ``MIN_HORIZONTAL_STEP_M`` horizontally). The
    lateral direction has no offsets.

    Yaw: the same spline through the linear interpolation of the yaw at the control times
    (no offsets), so yaw rate and acceleration vanish at both ends. The touch-down yaw is
    unwrapped to within pi of the lift-off yaw (the foot turns the short way).

    Everything is linear in the offsets [dz1, dz2, dz3, dy1, dy2, dy3], so the bases and
    the exact offset Jacobians are precomputed here and ``evaluate`` costs three small
    matrix products.

    Args:
        lift_off_pose: (x_m, y_m, z_m, yaw_rad) of the foot at lift-off, world frame.
        touch_down_pose: (x_m, y_m, z_m, yaw_rad) of the foot at touch-down, world frame.
        swing_time_s: Swing duration in [s], > 0.
        t_s: Sample times in [s] from lift-off, (n,); clipped to [0, swing_time_s].
        spline: Spline timing; must have 3 control points. Default ``DEFAULT_SWING_SPLINE``.
    """

    def __init__(
        self,
        lift_off_pose,
        touch_down_pose,
        swing_time_s: float,
        t_s,
        spline: CubicSwingSpline = DEFAULT_SWING_SPLINE,
    ) -> None:
        if spline.n_values != 5:
            raise PlanningError(
                f"SwingFootTrajectory needs a spline with 3 control points, got "
                f"{spline.n_values - 2}"
            )
        pose0 = _pose4(lift_off_pose, "lift_off_pose")
        pose1 = _pose4(touch_down_pose, "touch_down_pose")
        self.spline = spline
        self.swing_time_s = _check_duration(swing_time_s)
        self.t_s = _read_only(np.atleast_1d(np.asarray(t_s, dtype=float)).copy())
        p0, p1 = pose0[:3], pose1[:3]
        step_world_m = p1 - p0
        horizontal = np.array([step_world_m[0], step_world_m[1], 0.0])
        length_m = float(np.linalg.norm(horizontal))
        if length_m > MIN_HORIZONTAL_STEP_M:
            sagittal = horizontal / length_m
        else:
            sagittal = np.array([np.cos(pose1[3]), np.sin(pose1[3]), 0.0])
        vertical = np.array([0.0, 0.0, 1.0])
        self.sagittal_dir_world = _read_only(sagittal)  # (3,)
        tau_c = spline.control_fractions  # (3,)

        values = np.empty((5, 3))
        values[0], values[1] = p0, p1
        values[2:] = p0 + tau_c[:, None] * step_world_m
        self.line_control_points_world_m = _read_only(values[2:].copy())  # (3, 3)
        self._base_values = values  # (5, 3)
        # d values / d offsets, (5, 3, 6) for offsets [dz1, dz2, dz3, dy1, dy2, dy3].
        dvalues = np.zeros((5, 3, 6))
        for j in range(3):
            dvalues[2 + j, :, j] = vertical
            dvalues[2 + j, :, 3 + j] = sagittal
        self._dvalues = dvalues

        basis = spline.basis(self.swing_time_s, self.t_s)
        self.basis = basis
        self.dpos_doffsets = _read_only(np.einsum("nr,rao->nao", basis.pos_basis, dvalues))
        self.dvel_doffsets = _read_only(np.einsum("nr,rao->nao", basis.vel_basis, dvalues))
        self.dacc_doffsets = _read_only(np.einsum("nr,rao->nao", basis.acc_basis, dvalues))

        yaw0 = pose0[3]
        yaw1 = yaw0 + _wrap_angle(pose1[3] - yaw0)
        yaw_values = np.concatenate([[yaw0, yaw1], yaw0 + tau_c * (yaw1 - yaw0)])
        self._yaw = tuple(
            _read_only(b @ yaw_values) for b in (basis.pos_basis, basis.vel_basis, basis.acc_basis)
        )

    def control_values(self, dz_m, dy_m) -> np.ndarray:
        """Spline inputs (5, 3) = [p0, p1, control point 1..3] in world frame [m]."""
        offsets = np.concatenate([_offsets3(dz_m, "dz_m"), _offsets3(dy_m, "dy_m")])
        return self._base_values + self._dvalues @ offsets

    def evaluate(self, dz_m, dy_m) -> SwingFootState:
        """Swing-foot state at the grid ``t_s`` for vertical offsets ``dz_m`` (3,) [m] and
        sagittal offsets ``dy_m`` (3,) [m] of the control points from the straight line."""
        values = self.control_values(dz_m, dy_m)
        basis = self.basis
        return SwingFootState(
            basis.pos_basis @ values,
            basis.vel_basis @ values,
            basis.acc_basis @ values,
            *self._yaw,
        )


def swing_foot_state(
    lift_off_pose,
    touch_down_pose,
    swing_time_s: float,
    dz_m,
    dy_m,
    t_s,
    spline: CubicSwingSpline = DEFAULT_SWING_SPLINE,
) -> SwingFootState:
    """One-shot :meth:`SwingFootTrajectory.evaluate`; build the class to reuse a grid."""
    trajectory = SwingFootTrajectory(lift_off_pose, touch_down_pose, swing_time_s, t_s, spline)
    return trajectory.evaluate(dz_m, dy_m)
