"""Parameter sets p_opt of the optimisation (paper Sec. III-C and IV).

A parameterisation maps a vector p_opt to the walking pattern's inputs of the step (its
`StepParams`) and gives the bounds of p_opt. Two ship:
- `n7` (`ControlPointParameterization`): the swing foot's three vertical and three sagittal
  control-point offsets and the CoM height H, n_opt = 2 n_F,opt + 1 = 7;
- `n3` (`ReducedParameterization`): dz, dy and H, one `planner.swing_parameters.SwingParameters`
  (`swing(p)`); the outer control points move with the middle ones by the fixed factors
  of `WalkingConfig` (the paper's reduced set).
A third one only has to implement the `Parameterization` protocol and be registered in
`PARAMETERIZATIONS`; the optimiser never looks inside. `FootPitchExtension` adds the swing
pitch and the toe-off angle to either (`n3+pitch`, `n7+pitch`): the loop optimises those on
the steps over obstacles.

Bounds from the kinematics (`KinematicBounds.from_robot`), for a step of length L:
- H in [H_min(L), H_max(L)]: the CoM height at which, in double support with the feet L
  apart, both knees stay between `knee_min_deg` = 50 (away from the stretched-knee
  singularity where the damped inverse loses accuracy and the stabiliser its room; it
  gives H_max = 0.89 m for 0.3 m steps, near the paper's 0.885 m) and `knee_max_deg`;
  and H at least what keeps the rear foot's ankle within its margined range
  (`ankle_flexion_max_rad`) with that foot flat and the hip midway: at the step's end the
  stance foot is the rear foot of the next double support and stays flat until its toe-off,
  and a lower hip bends that ankle further (H 0.79 m after a 0.65 m step over a 0.15 m bar
  needed 57 degrees of it, 43 allowed, and no set of the trailing step was feasible).
  Where that exceeds the knee bound (steps over about 0.45 m) the ankle wins: H_max is
  raised to it;
- vertical offsets in [dz_min, dz_max]: on a step over an obstacle dz_min is the planner's
  design (`raised_dz_floor_m`); elsewhere dz_min = the nominal dz (`NOMINAL_DZ_M`), is not
  kinematic but a margin: the floor is not in the collision model, and with 2 cm the
  optimiser (whose cost falls with the swing height) made the simulated feet scuff and
  stumble; dz_max is the sole height the swing foot reaches at
  mid-swing with the stance leg at the nominal H, the swing knee at `knee_max_deg` and the
  thigh horizontal at most;
- sagittal offsets within +-`dy_fraction` x L (the control points stay between lift-off and
  touch-down, so the foot never moves backwards).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
import pinocchio as pin

from optimizer.exceptions import OptimizerError
from planner.step_over import (
    JOINT_MARGIN_RAD,
    MAX_CLEARANCE_M,
    SOLE_FRONT_M,
    leg_ik,
    pitched_dz_m,
)
from planner.swing_parameters import (
    MAX_FOOT_PITCH_RAD,
    NOMINAL_DZ_M,
    VERTICAL_FACTORS,
    SwingParameters,
)
from planner.walking_pattern import MovementParams, StepParams, WalkingConfig


@dataclass(frozen=True)
class KinematicBounds:
    """Leg geometry behind the parameter bounds [m]."""

    thigh_m: float
    shank_m: float
    ankle_height_m: float
    com_above_hip_m: float  # CoM height above the hip joints in `home`
    knee_min_deg: float = 50.0
    knee_max_deg: float = 100.0
    #: Largest ankle flexion (toes up) less the 5 degree joint margin [rad].
    ankle_flexion_max_rad: float = math.radians(43.0)
    dy_fraction: float = 0.4
    min_dz_m: float = NOMINAL_DZ_M

    @classmethod
    def from_robot(cls, model: pin.Model | None = None) -> KinematicBounds:
        from robot.kinematics import load_pin_model, mj_to_pin_q
        from robot.model import home_qpos

        model = model if model is not None else load_pin_model()
        data = model.createData()
        q = mj_to_pin_q(home_qpos())
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        com = pin.centerOfMass(model, data, q)

        def joint_pos(name: str) -> np.ndarray:
            return data.oMi[model.getJointId(name)].translation

        hip, knee, ankle = (
            joint_pos(f"left_{j}") for j in ("hip_flexion", "knee", "ankle_flexion")
        )
        sole = data.oMf[model.getFrameId("left_sole")].translation
        ankle_q = model.idx_qs[model.getJointId("left_ankle_flexion")]
        return cls(
            thigh_m=float(np.linalg.norm(knee - hip)),
            shank_m=float(np.linalg.norm(ankle - knee)),
            ankle_height_m=float(ankle[2] - sole[2]),
            com_above_hip_m=float(com[2] - hip[2]),
            ankle_flexion_max_rad=float(model.upperPositionLimit[ankle_q]) - JOINT_MARGIN_RAD,
        )

    def _leg_length(self, knee_deg: float) -> float:
        """Hip-to-ankle distance at a knee angle (law of cosines)."""
        a, b = self.thigh_m, self.shank_m
        k = math.radians(knee_deg)
        return math.sqrt(a * a + b * b + 2 * a * b * math.cos(k))

    def com_height_range(self, step_length_m: float) -> tuple[float, float]:
        half = 0.5 * abs(step_length_m)
        top = self.com_above_hip_m + self.ankle_height_m

        def height(knee_deg: float) -> float:
            leg = self._leg_length(knee_deg)
            return top + math.sqrt(max(leg * leg - half * half, 0.0))

        low = max(height(self.knee_max_deg), self._ankle_height(half))
        return low, max(height(self.knee_min_deg), low)

    def _ankle_height(self, half_step_m: float) -> float:
        """Lowest CoM height [m] at which a flat foot ``half_step_m`` behind the hip keeps
        its ankle flexion within ``ankle_flexion_max_rad`` (bisection on the hip height; the
        flexion grows as the hip lowers)."""
        a, b = self.thigh_m, self.shank_m
        lo, hi = 0.0, math.sqrt(max((a + b) ** 2 - half_step_m**2, 0.0))
        for _ in range(40):
            h = 0.5 * (lo + hi)
            ik = leg_ik(-half_step_m, h, a, b)
            if ik is None or ik[2] <= self.ankle_flexion_max_rad:
                hi = h
            else:
                lo = h
        return self.com_above_hip_m + self.ankle_height_m + hi

    def ranges(self, step_length_m: float, com_height_m: float) -> dict[str, tuple[float, float]]:
        """Bounds of the movement parameters of a step of this length [m]."""
        dy = self.dy_fraction * max(step_length_m, 0.05)
        return {
            "vertical": (self.min_dz_m, self.max_dz_m(com_height_m)),
            "sagittal": (-dy, dy),
            "H": self.com_height_range(step_length_m),
        }

    def max_dz_m(self, com_height_m: float) -> float:
        """Largest dz [m]: the sole height the swing foot reaches at mid-swing with the
        stance leg at CoM height ``com_height_m`` [m] (module docstring)."""
        hip_z = com_height_m - self.com_above_hip_m
        # thigh at most horizontal, the shank bent knee_max from it: it hangs
        # (knee_max - 90 deg) behind the vertical
        k = math.radians(self.knee_max_deg)
        shank_drop = self.shank_m * math.cos(k - math.pi / 2)
        return hip_z - shank_drop - self.ankle_height_m


def raised_dz_floor_m(step: StepParams) -> float:
    """The lowest dz [m] the optimiser may give the step: for a step over an obstacle the
    planner's design (its foothold's swing, which keeps the level sole
    `planner.step_over.STEP_OVER_MARGIN_M` above the obstacle's top wherever it is over it),
    else 0. The prediction sees the planned feet, MuJoCo's feet follow them 1-3 cm off: a
    swing the prediction passes a few centimetres from an obstacle hits it when executed
    (paper_experiment: the descent lowered a step-over's dz from 0.19 to 0.03 m, its toe hit
    the bar and the robot fell). The optimiser may raise a step-over, not lower it below
    the design."""
    swing = step.foothold.swing
    return float(swing.dz_m) if swing is not None and swing.raised else 0.0


def _box(ranges: dict, kinds: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    return np.array([ranges[k][0] for k in kinds]), np.array([ranges[k][1] for k in kinds])


class Parameterization(Protocol):
    """Maps p_opt to the pattern's inputs of one step."""

    name: str
    n: int
    labels: tuple[str, ...]

    def initial(self, step: StepParams) -> np.ndarray: ...

    def apply(self, p: np.ndarray, step: StepParams) -> StepParams: ...

    def bounds(self, step: StepParams, step_length_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds (n,) for a step of that stance-to-foothold length."""
        ...

    def as_dict(self, p: np.ndarray, step: StepParams | None = None) -> dict:
        """summary.json's form of p (with the pitch and toe-off of `step`, which p does not
        include)."""
        ...


@dataclass(frozen=True)
class ReducedParameterization:
    """n_opt = 3: (dz, dy, H); outer control points move by the config's fixed factors."""

    config: WalkingConfig
    limits: KinematicBounds
    name: str = "n3"
    n: int = 3
    labels: tuple[str, ...] = ("dz", "dy", "H")

    def initial(self, step: StepParams) -> np.ndarray:
        s = step.swing
        return np.array([s.dz_m, s.dy_m, s.com_height_m])

    def swing(self, p: np.ndarray, step: StepParams | None = None) -> SwingParameters:
        """p_opt = (dz [m], dy [m], H [m]) as the step's swing parameters (with the step's
        pitch and toe-off, which p_opt does not include)."""
        base = step.swing if step is not None else SwingParameters()
        return base.with_reduced(float(p[0]), float(p[1]), float(p[2]))

    def apply(self, p: np.ndarray, step: StepParams) -> StepParams:
        return replace(step, movement=MovementParams.from_swing(self.swing(p, step)))

    def bounds(self, step: StepParams, step_length_m: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
        r = self.limits.ranges(step_length_m, self.config.com_height_m)
        lo, hi = _box(r, ("vertical", "sagittal", "H"))
        lo[0] = max(lo[0], raised_dz_floor_m(step))
        hi[0] = max(hi[0], lo[0])
        return lo, hi

    def as_dict(self, p: np.ndarray, step: StepParams | None = None) -> dict:
        """summary.json's ``params_ref`` / ``params_opt``: :meth:`SwingParameters.as_dict`."""
        return self.swing(p, step).as_dict()


@dataclass(frozen=True)
class ControlPointParameterization:
    """n_opt = 7: three vertical, three sagittal control-point offsets, and H."""

    config: WalkingConfig
    limits: KinematicBounds
    name: str = "n7"
    n: int = 7
    labels: tuple[str, ...] = ("v1", "v2", "v3", "s1", "s2", "s3", "H")

    def initial(self, step: StepParams) -> np.ndarray:
        m = step.movement
        return np.array([*m.vertical_m, *m.sagittal_m, m.com_height_m])

    def apply(self, p: np.ndarray, step: StepParams) -> StepParams:
        movement = replace(
            step.movement,
            vertical_m=tuple(float(v) for v in p[0:3]),
            sagittal_m=tuple(float(v) for v in p[3:6]),
            com_height_m=float(p[6]),
        )
        return replace(step, movement=movement)

    def bounds(self, step: StepParams, step_length_m: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
        r = self.limits.ranges(step_length_m, self.config.com_height_m)
        lo, hi = _box(r, ("vertical",) * 3 + ("sagittal",) * 3 + ("H",))
        # the floor margin applies to the middle point; the outer ones keep their factors
        lo[0:3] = np.maximum(lo[0:3], raised_dz_floor_m(step)) * np.asarray(VERTICAL_FACTORS)
        hi[0:3] = np.maximum(hi[0:3], lo[0:3])
        return lo, hi

    def as_dict(self, p: np.ndarray, step: StepParams | None = None) -> dict:
        movement = step.movement if step is not None else None
        return {
            "vertical": [float(v) for v in p[0:3]],
            "sagittal": [float(v) for v in p[3:6]],
            "H": float(p[6]),
            "pitch": movement.pitch_rad if movement is not None else 0.0,
            "toe_off": movement.toe_off_rad if movement is not None else 0.0,
        }


@dataclass(frozen=True)
class FootPitchExtension:
    """A parameterisation extended by the swing pitch and the toe-off angle [rad] (the last
    two components of p): the loop uses it on steps with a raised swing (steps over an
    obstacle), where the trailing foot's pitch and toe-off decide whether the leg stays in
    its joint ranges; ordinary steps keep the base set (their pitch and toe-off, if any,
    stay the planner's). Both in [0, MAX_FOOT_PITCH_RAD]."""

    base: Parameterization

    @property
    def name(self) -> str:
        return f"{self.base.name}+pitch"

    @property
    def n(self) -> int:
        return self.base.n + 2

    @property
    def labels(self) -> tuple[str, ...]:
        return (*self.base.labels, "pitch", "toe_off")

    def initial(self, step: StepParams) -> np.ndarray:
        m = step.movement
        return np.concatenate([self.base.initial(step), [m.pitch_rad, m.toe_off_rad]])

    def _with_pitch(self, p: np.ndarray, step: StepParams) -> StepParams:
        movement = replace(step.movement, pitch_rad=float(p[-2]), toe_off_rad=float(p[-1]))
        return replace(step, movement=movement)

    def _vertical(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the base set's vertical offsets in p and their factors of dz."""
        labels = self.base.labels
        if "dz" in labels:
            return np.array([labels.index("dz")]), np.ones(1)
        idx = [labels.index(v) for v in ("v1", "v2", "v3") if v in labels]
        return np.array(idx, dtype=int), np.asarray(VERTICAL_FACTORS)[: len(idx)]

    def toe_floor(self, p: np.ndarray, step: StepParams) -> np.ndarray:
        """p with a step-over's vertical offsets raised to at least the planner's design
        plus the pitched toe's drop SOLE_FRONT sin(max(pitch, toe-off)) (up to the highest
        swing the leg can follow, `planner.step_over.MAX_CLEARANCE_M`), as
        `planner.trailing_foot` designs them: pitching the foot further lowers its toe tip,
        and the descent, free to trade a larger pitch for a lower dz, clipped the trailing
        toe on the obstacle's near edge by 0.1-1.3 mm on three courses. Other steps: p
        unchanged."""
        floor = raised_dz_floor_m(step)
        if floor <= 0.0:
            return p
        idx, factors = self._vertical()
        tilt = max(float(p[-2]), float(p[-1]))  # the swing starts at the toe-off's pitch
        out = np.array(p, dtype=float)
        out[idx] = np.maximum(out[idx], pitched_dz_m(floor, tilt) * factors)
        return out

    def apply(self, p: np.ndarray, step: StepParams) -> StepParams:
        p = self.toe_floor(p, step)
        return self.base.apply(p[:-2], self._with_pitch(p, step))

    def bounds(self, step: StepParams, step_length_m: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
        """The base set's bounds; on a step over an obstacle the pitch and the toe-off (the
        swing's first pitch) in [0, the largest whose toe drop the swing can still lift
        above the planner's design] (`toe_floor`; at least the planner's own angles), else
        in [0, MAX_FOOT_PITCH_RAD]: a larger angle hangs the toe below the design's
        clearance."""
        lo, hi = self.base.bounds(step, step_length_m)
        pitch_hi = toe_off_hi = MAX_FOOT_PITCH_RAD
        floor = raised_dz_floor_m(step)
        if floor > 0.0:
            room = max(MAX_CLEARANCE_M - floor, 0.0) / SOLE_FRONT_M
            liftable = min(math.asin(min(room, 1.0)), MAX_FOOT_PITCH_RAD)
            pitch_hi = max(liftable, step.movement.pitch_rad)
            toe_off_hi = max(liftable, step.movement.toe_off_rad)
        return np.append(lo, [0.0, 0.0]), np.append(hi, [pitch_hi, toe_off_hi])

    def as_dict(self, p: np.ndarray, step: StepParams | None = None) -> dict:
        if step is not None:
            p = self.toe_floor(p, step)
        out = self.base.as_dict(p[:-2], step)
        out["pitch"], out["toe_off"] = float(p[-2]), float(p[-1])
        return out


PARAMETERIZATIONS = {"n3": ReducedParameterization, "n7": ControlPointParameterization}


def make_parameterization(
    name: str, config: WalkingConfig, limits: KinematicBounds
) -> Parameterization:
    try:
        cls = PARAMETERIZATIONS[name]
    except KeyError:
        raise OptimizerError(
            f"unknown parameterisation '{name}'; available: {sorted(PARAMETERIZATIONS)}"
        ) from None
    return cls(config, limits)
