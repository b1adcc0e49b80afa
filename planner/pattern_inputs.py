"""The walking pattern's inputs and boundary state (paper eq. 1: w_d(t) = traj(w_d,cur, p_wp)).

`WalkingConfig` (timing and shape constants), `MassModel` (the three-mass model's numbers),
`MovementParams` (p_mv: the swing control-point offsets and H, from one
`planner.swing_parameters.SwingParameters`), `StepParams` (p_wp of one step) and
`PatternState` (w_d,cur, the planned state at a step boundary) with its helpers. The pattern
itself is :mod:`planner.walking_pattern`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.com_collocation import ThreeMassModel
from planner.exceptions import PlanningError
from planner.footstep_plan import Foothold
from planner.swing_parameters import (
    NOMINAL_COM_HEIGHT_M,
    NOMINAL_DY_M,
    NOMINAL_DZ_M,
    SAGITTAL_FACTORS,
    VERTICAL_FACTORS,
    SwingParameters,
)
from robot.model import CONTROL_PERIOD_S


@dataclass(frozen=True)
class WalkingConfig:
    """Timing and shape constants of the walking pattern.

    Attributes:
        double_support_fraction: Share of T_step spent in double support, (0, 0.5).
        first_double_support_s: Double support of the first step from standing [s] (the
            CoM shifts from between the feet onto the stance foot).
        stop_double_support_s: Double support of the stop at the end of a plan [s].
        stop_hold_s: Standing still after the stop, part of the horizon [s].
        knot_spacing_s: Largest spacing of the collocation knots [s].
        support_point_forward_m: Reference CoP in single support, ahead of the sole frame
            along the foot [m] (the middle of the main sole).
        com_height_m: Nominal H [m] (CoM height above the stance sole).
        dz_m: Nominal dz [m] (middle vertical control point above the line).
        vertical_factors: Vertical offsets of the three control points per unit dz.
        sagittal_factors: Sagittal offsets of the three control points per unit dy.
        horizon_steps: n_steps, the steps the CoM plan looks ahead (including this one).
        time_quantum_s: Phase durations are whole multiples of this (the control period),
            so that a step's ticks cover it exactly.
    """

    double_support_fraction: float = 0.2
    first_double_support_s: float = 0.7
    stop_double_support_s: float = 0.7
    stop_hold_s: float = 1.0
    knot_spacing_s: float = 0.02
    support_point_forward_m: float = 0.015
    com_height_m: float = NOMINAL_COM_HEIGHT_M
    horizon_steps: int = 3
    time_quantum_s: float = CONTROL_PERIOD_S

    @property
    def nominal_swing(self) -> SwingParameters:
        """The swing of a step the footstep planner did not raise: dz, dy = 0, H."""
        return SwingParameters(NOMINAL_DZ_M, NOMINAL_DY_M, self.com_height_m)

    def quantize(self, duration_s: float) -> float:
        """The duration rounded to a whole number (>= 1) of time quanta [s]."""
        q = self.time_quantum_s
        return max(1, round(duration_s / q)) * q

    def __post_init__(self) -> None:
        if not 0.0 < self.double_support_fraction < 0.5:
            raise PlanningError(
                f"double_support_fraction must be in (0, 0.5), got {self.double_support_fraction}"
            )
        for name in ("first_double_support_s", "stop_double_support_s", "knot_spacing_s"):
            if getattr(self, name) <= 0.0:
                raise PlanningError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.stop_hold_s < 0.0:
            raise PlanningError(f"stop_hold_s must be >= 0, got {self.stop_hold_s}")
        if not 0.5 <= self.com_height_m <= 1.2:
            raise PlanningError(f"com_height_m must be in [0.5, 1.2], got {self.com_height_m}")
        if self.horizon_steps < 1:
            raise PlanningError(f"horizon_steps must be >= 1, got {self.horizon_steps}")


@dataclass(frozen=True)
class MassModel:
    """The three-mass model's numbers, from the robot model.

    Attributes:
        m_trunk_kg: Upper body + pelvis (+ hip links) [kg].
        m_leg_kg: One leg below the hip joints (thigh to toe) [kg].
        leg_point_sole_m: The leg mass's position in the sole frame in `home` [m], (3,).
    """

    m_trunk_kg: float
    m_leg_kg: float
    leg_point_sole_m: tuple[float, float, float]

    @property
    def total_kg(self) -> float:
        return self.m_trunk_kg + 2.0 * self.m_leg_kg

    def three_mass(self) -> ThreeMassModel:
        return ThreeMassModel(m_trunk=self.m_trunk_kg, m_leg=self.m_leg_kg)

    def single_mass(self) -> MassModel:
        """All mass in the trunk (the comparison model of the tests)."""
        return MassModel(self.total_kg, 0.0, self.leg_point_sole_m)


@dataclass(frozen=True)
class MovementParams:
    """p_mv of one step: swing control-point offsets [m], CoM height H [m], the swing foot's
    pitch amplitude and the toe-off angle before lift-off [rad] (see
    :class:`planner.swing_parameters.SwingParameters`)."""

    vertical_m: tuple[float, float, float]
    sagittal_m: tuple[float, float, float]
    com_height_m: float
    pitch_rad: float = 0.0
    toe_off_rad: float = 0.0

    @classmethod
    def from_swing(cls, swing: SwingParameters) -> MovementParams:
        """The paper's n_opt = 3 set: offsets = dz, dy times the fixed factors of
        :mod:`planner.swing_parameters` (the same ones the footstep planner designs with)."""
        return cls(
            tuple(float(f * swing.dz_m) for f in VERTICAL_FACTORS),
            tuple(float(f * swing.dy_m) for f in SAGITTAL_FACTORS),
            float(swing.com_height_m),
            float(swing.pitch_rad),
            float(swing.toe_off_rad),
        )

    @property
    def dz_m(self) -> float:
        """dz: the middle vertical control-point offset [m]."""
        return self.vertical_m[1]

    @property
    def dy_m(self) -> float:
        """dy: the middle sagittal control-point offset [m]."""
        return self.sagittal_m[1]

    @property
    def swing(self) -> SwingParameters:
        """The reduced set (dz, dy, H) of these movement parameters (the middle offsets)."""
        return SwingParameters(
            self.vertical_m[1],
            self.sagittal_m[1],
            self.com_height_m,
            self.pitch_rad,
            self.toe_off_rad,
        )


@dataclass(frozen=True)
class StepParams:
    """p_wp of one step: the swing foot's target, the step time and the movement."""

    foothold: Foothold
    step_time_s: float
    movement: MovementParams

    def __post_init__(self) -> None:
        if not self.step_time_s > 0.0:
            raise PlanningError(f"step_time_s must be > 0, got {self.step_time_s}")

    @property
    def swing(self) -> SwingParameters:
        """The step's swing parameters (dz, dy, H): what summary.json's ``params_ref``
        holds (``swing.as_dict()``)."""
        return self.movement.swing


@dataclass(frozen=True)
class PatternState:
    """w_d,cur: the planned state at a step boundary (both feet on the ground).

    Attributes:
        time_s: Episode time of the boundary [s].
        com_pos_m: Planned CoM position, world [m], (3,).
        com_vel_mps: Planned CoM velocity, world [m/s], (3,).
        feet: Current footholds, {"left": Foothold, "right": Foothold}.
        support_point_m: Reference CoP at this moment, world (x, y) [m].
        standing: True before the first step (CoM between the feet at rest).
    """

    time_s: float
    com_pos_m: np.ndarray
    com_vel_mps: np.ndarray
    feet: dict[str, Foothold]
    support_point_m: np.ndarray
    standing: bool = False


def transform_state(state: PatternState, yaw_rad: float, t_xy_m: np.ndarray) -> PatternState:
    """The state moved by the planar rigid motion p -> Rz(yaw) p + t (world frame)."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    R = np.array([[c, -s], [s, c]])

    def move(f: Foothold) -> Foothold:
        x, y = R @ np.array([f.x, f.y]) + t_xy_m
        return Foothold(f.foot, float(x), float(y), f.z, f.yaw + yaw_rad, f.swing)

    com = state.com_pos_m.copy()
    com[:2] = R @ com[:2] + t_xy_m
    vel = state.com_vel_mps.copy()
    vel[:2] = R @ vel[:2]
    return PatternState(
        state.time_s,
        com,
        vel,
        {k: move(f) for k, f in state.feet.items()},
        R @ np.asarray(state.support_point_m) + t_xy_m,
        state.standing,
    )


def support_point(foothold: Foothold, config: WalkingConfig) -> np.ndarray:
    """The single-support reference CoP on a foot, world (x, y) [m]."""
    c, s = np.cos(foothold.yaw), np.sin(foothold.yaw)
    d = config.support_point_forward_m
    return np.array([foothold.x + c * d, foothold.y + s * d])


def standing_state(
    time_s: float, com_pos_m: np.ndarray, feet: dict[str, Foothold], config: WalkingConfig
) -> PatternState:
    """The state of a robot standing still (CoP midway between the support points)."""
    mid = 0.5 * (support_point(feet["left"], config) + support_point(feet["right"], config))
    return PatternState(
        time_s, np.asarray(com_pos_m, float).copy(), np.zeros(3), dict(feet), mid, standing=True
    )


__all__ = [
    "MassModel",
    "MovementParams",
    "PatternState",
    "StepParams",
    "WalkingConfig",
    "standing_state",
    "support_point",
    "transform_state",
]
