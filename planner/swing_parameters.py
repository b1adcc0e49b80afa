"""The swing parameters of one step, as one typed value from the planner to the recording.

The paper's reduced parameter set p_opt (Sec. III-C, n3): dz, the vertical displacement of
the swing foot's middle control point above the straight lift-off -> touch-down line; dy,
its sagittal displacement along the step; H, the CoM height at the end of the step (above
the stance sole). The footstep planner sets dz and dy (raised over an obstacle), the
planning unit H; the pattern, the optimiser, summary.json (`params_ref`, `params_opt` with
the keys "dz", "dy", "H") and the recording all read this one value.

Two more values shape a step over an obstacle: the swing foot's pitch amplitude
(toe down, positive) with which the trailing foot passes the obstacle, and the toe-off angle
to which the rear foot's heel rises about the toe joint in the double support before
lift-off (the toe segment stays on the ground). The footstep planner sets them for the
steps that need them; the optimiser's parameterisations carry them unchanged (summary.json:
"pitch", "toe_off" [rad] beside "dz", "dy", "H").

The nominal values and the fixed factors by which the outer control points follow the
middle ones (the n3 set's mapping to the spline's three control points) are defined here and
nowhere else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from planner.exceptions import PlanningError

#: dz of a normal step [m] (notes methods.md Sec. 4: about 0.03 m normally).
NOMINAL_DZ_M = 0.03
#: dy of a normal step [m].
NOMINAL_DY_M = 0.0
#: Nominal walking CoM height H above the soles [m] (the paper's Fig. 10, Lola's `home`).
NOMINAL_COM_HEIGHT_M = 0.88
#: Vertical offsets of the swing spline's three control points per unit dz.
VERTICAL_FACTORS = (0.8, 1.0, 0.8)
#: Sagittal offsets of the swing spline's three control points per unit dy.
SAGITTAL_FACTORS = (0.5, 1.0, 0.5)
#: Pitch of the swing foot at the three control points per unit pitch amplitude: toe down
#: early in the swing, where the trailing foot passes the obstacle's near edge, level from
#: the last control point to touch-down.
PITCH_FACTORS = (1.0, 1.0, 0.6)
#: Largest swing pitch and toe-off angle [rad]: the toe joint's range (about 49 degrees)
#: less the 5 degree margin bounds the toe-off; the swing pitch is bounded alike.
MAX_FOOT_PITCH_RAD = math.radians(44.0)
#: dz above NOMINAL_DZ_M by more than this [m] (or dy != 0) is a raised swing.
RAISED_TOL_M = 1e-9


def is_raised(dz_m: float, dy_m: float) -> bool:
    """A swing (dz [m], dy [m]) raised above the nominal one: a step over an obstacle (the
    A* expansion calls this on floats, without building a SwingParameters)."""
    return dz_m > NOMINAL_DZ_M + RAISED_TOL_M or dy_m != 0.0


@dataclass(frozen=True)
class SwingParameters:
    """dz, dy and H of one step.

    Attributes:
        dz_m: Vertical swing displacement dz [m], >= 0.
        dy_m: Sagittal swing displacement dy [m] along the step (positive forward).
        com_height_m: CoM height H at the end of the step above the stance sole [m], > 0.
        pitch_rad: Swing-foot pitch amplitude [rad], toe down positive, in
            [0, MAX_FOOT_PITCH_RAD] (:data:`PITCH_FACTORS` shape it over the swing).
        toe_off_rad: Toe-off angle of the lifting foot before lift-off [rad], heel up
            positive, in [0, MAX_FOOT_PITCH_RAD].
    """

    dz_m: float = NOMINAL_DZ_M
    dy_m: float = NOMINAL_DY_M
    com_height_m: float = NOMINAL_COM_HEIGHT_M
    pitch_rad: float = 0.0
    toe_off_rad: float = 0.0

    def __post_init__(self) -> None:
        for name in ("dz_m", "dy_m", "com_height_m", "pitch_rad", "toe_off_rad"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise TypeError(f"SwingParameters.{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise PlanningError(f"SwingParameters.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.dz_m < 0.0:
            raise PlanningError(f"SwingParameters.dz_m must be >= 0 m, got {self.dz_m!r}")
        if self.com_height_m <= 0.0:
            raise PlanningError(
                f"SwingParameters.com_height_m must be > 0 m, got {self.com_height_m!r}"
            )
        for name in ("pitch_rad", "toe_off_rad"):
            value = getattr(self, name)
            if not 0.0 <= value <= MAX_FOOT_PITCH_RAD + 1e-12:
                raise PlanningError(
                    f"SwingParameters.{name} must be in [0, {MAX_FOOT_PITCH_RAD:.4f}] rad, "
                    f"got {value!r}"
                )

    @property
    def raised(self) -> bool:
        """The swing is raised above the nominal one (a step over an obstacle): dz above
        :data:`NOMINAL_DZ_M` or dy not zero."""
        return is_raised(self.dz_m, self.dy_m)

    def with_com_height(self, com_height_m: float) -> SwingParameters:
        """The same swing with CoM height H = ``com_height_m`` [m]."""
        return replace(self, com_height_m=com_height_m)

    def with_reduced(self, dz_m: float, dy_m: float, com_height_m: float) -> SwingParameters:
        """The same pitch and toe-off with the reduced set (dz, dy, H) replaced."""
        return replace(self, dz_m=dz_m, dy_m=dy_m, com_height_m=com_height_m)

    def as_dict(self) -> dict[str, float]:
        """The summary.json form (a contract): {"dz": [m], "dy": [m], "H": [m], "pitch":
        [rad], "toe_off": [rad]}."""
        return {
            "dz": self.dz_m,
            "dy": self.dy_m,
            "H": self.com_height_m,
            "pitch": self.pitch_rad,
            "toe_off": self.toe_off_rad,
        }

    @classmethod
    def from_dict(cls, values: dict[str, float]) -> SwingParameters:
        """Inverse of :meth:`as_dict` (a dict without "pitch" / "toe_off": level, no
        toe-off, as summaries before issue 13 wrote them)."""
        return cls(
            float(values["dz"]),
            float(values["dy"]),
            float(values["H"]),
            float(values.get("pitch", 0.0)),
            float(values.get("toe_off", 0.0)),
        )


NOMINAL_SWING = SwingParameters()

__all__ = [
    "MAX_FOOT_PITCH_RAD",
    "PITCH_FACTORS",
    "NOMINAL_COM_HEIGHT_M",
    "NOMINAL_DY_M",
    "NOMINAL_DZ_M",
    "NOMINAL_SWING",
    "SAGITTAL_FACTORS",
    "VERTICAL_FACTORS",
    "SwingParameters",
]
