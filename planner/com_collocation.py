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
- :func:`solve_collocation` (:mod:`planner.collocation`): the generic BVP solver, returns a
  :class:`KnotSpline`.
- :class:`ThreeMassModel`, :func:`solve_three_mass`, :class:`ThreeMassSolution`: trunk plus one
  point mass per leg; ``m_leg = 0`` gives the single point-mass model.
- :func:`natural_end_state`, :func:`trunk_from_com`: boundary-condition helpers.
- :func:`zmp_of_point_masses`: ZMP of a set of point masses, for tests and comparisons.

Units: time in [s], lengths in [m], masses in [kg], accelerations in [m/s^2].
"""

from __future__ import annotations

import dataclasses

import numpy as np

from planner.collocation import (
    CollocationError,
    KnotSpline,
    Trajectory,
    check_knots,
    knot_array,
    solve_collocation,
)
from planner.exceptions import PlanningError

GRAVITY = 9.81  # [m/s^2]
N_LEGS = 2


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


def _balance_ode(model: ThreeMassModel, knots, cop, z_c, zdd_c, leg_pos, leg_acc) -> tuple:
    """The coefficients (alpha, gamma, tau) of :func:`solve_three_mass`'s ODE and the trunk
    height z_t [m] and its acceleration zdd_t [m/s^2] at the knots (see its docstring).

    Raises:
        PlanningError: the trunk is not above the CoP plane at an interior knot.
    """
    n1 = knots.size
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
    return alpha, gamma, tau, z_t, zdd_t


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
    check_knots(knots)
    n1 = knots.size
    cop = np.asarray(cop, dtype=float)
    if cop.shape != (n1, 3):
        raise PlanningError(f"cop must have shape ({n1}, 3), got {cop.shape}")
    z_c = knot_array("com_height", com_height, n1)
    zdd_c = knot_array("com_height_acc", com_height_acc, n1)
    leg_pos = np.asarray(leg_pos, dtype=float)
    leg_acc = np.asarray(leg_acc, dtype=float)
    for name, arr in (("leg_pos", leg_pos), ("leg_acc", leg_acc)):
        if arr.shape != (n1, N_LEGS, 3):
            raise PlanningError(f"{name} must have shape ({n1}, {N_LEGS}, 3), got {arr.shape}")
    alpha, gamma, tau, z_t, zdd_t = _balance_ode(model, knots, cop, z_c, zdd_c, leg_pos, leg_acc)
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


__all__ = [
    "GRAVITY",
    "CollocationError",
    "KnotSpline",
    "ThreeMassModel",
    "ThreeMassSolution",
    "Trajectory",
    "natural_end_state",
    "solve_collocation",
    "solve_three_mass",
    "trunk_from_com",
    "zmp_of_point_masses",
]

if __name__ == "__main__":
    _benchmark()
