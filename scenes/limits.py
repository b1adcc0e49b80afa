"""The valid ranges of a scene's numbers, shared by the TOML parser and the data model.

The parser checks a value where it knows the key path (``obstacles[2].size[0]``); the
dataclasses' ``__post_init__`` check the same ranges for scenes built in code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from scenes.exceptions import SceneError

DEFAULT_STEP_TIME_S = (0.7, 1.2)
MAX_VELOCITY_MPS = 2.0
MAX_STEP_TIME_S = 5.0
MAX_OBSTACLE_SIZE_M = 100.0
#: A scene's positions (poses' x and y, obstacles' centres) within this of the origin [m]:
#: far beyond, floats lose the robot's scale (a start at 1e300 m fell at once) and the
#: recording's floor grid and the step geometry overflow.
MAX_COORDINATE_M = 1000.0
MAX_CLEARANCE_M = 0.5
MAX_PUSH_FORCE_N = 2000.0
MAX_PUSH_DURATION_S = 5.0
MAX_OBSTACLE_SPEED_MPS = 2.0
UPPER_BODY_MASS_SCALE_RANGE = (0.5, 2.0)
#: A stair's rise [m]: above it a step is a wall, not a stair.
MAX_STAIR_RISE_M = 0.5
#: Rises of one flight (its treads are one box each).
MAX_STAIRS_STEPS = 100


@dataclass(frozen=True)
class Range:
    """Closed or half-open interval of valid values; ``unit`` is only for messages."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""

    def problem(self, value: float) -> str | None:
        if not math.isfinite(value):
            return f"must be finite, got {value!r}"
        too_low = value <= self.lo if self.lo_open else value < self.lo
        too_high = value >= self.hi if self.hi_open else value > self.hi
        if too_low or too_high:
            return f"must be {self.text()}, got {value!r}"
        return None

    def text(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        parts = []
        if self.lo > -math.inf:
            parts.append(f"{'>' if self.lo_open else '>='} {self.lo:g}{unit}")
        if self.hi < math.inf:
            parts.append(f"{'<' if self.hi_open else '<='} {self.hi:g}{unit}")
        return " and ".join(parts) if parts else "finite"


ANY_NUMBER = Range()
POSITION_RANGE = Range(-MAX_COORDINATE_M, MAX_COORDINATE_M, unit="m")
SIZE_RANGE = Range(0.0, MAX_OBSTACLE_SIZE_M, lo_open=True, unit="m")
SCALE_RANGE = Range(0.0, lo_open=True)
VELOCITY_RANGE = Range(0.0, MAX_VELOCITY_MPS, lo_open=True, unit="m/s")
STEP_TIME_RANGE = Range(0.0, MAX_STEP_TIME_S, lo_open=True, unit="s")
CLEARANCE_RANGE = Range(0.0, MAX_CLEARANCE_M, unit="m")
PUSH_TIME_RANGE = Range(0.0, unit="s")
COMMAND_TIME_RANGE = Range(0.0, unit="s")
PUSH_FORCE_RANGE = Range(-MAX_PUSH_FORCE_N, MAX_PUSH_FORCE_N, unit="N")
PUSH_DURATION_RANGE = Range(0.0, MAX_PUSH_DURATION_S, lo_open=True, unit="s")
RISE_RANGE = Range(0.0, MAX_STAIR_RISE_M, lo_open=True, unit="m")
MASS_SCALE_RANGE = Range(*UPPER_BODY_MASS_SCALE_RANGE)


def check_number(owner: str, name: str, value: float, rng: Range) -> float:
    """Validate one field in ``__post_init__``; returns it as float."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SceneError(f"{owner}.{name} must be a number, got {value!r}")
    problem = rng.problem(float(value))
    if problem:
        raise SceneError(f"{owner}.{name} {problem}")
    return float(value)


def check_vector(owner: str, name: str, value: Any, n: int, rng: Range) -> tuple:
    values = tuple(value)
    if len(values) != n:
        raise SceneError(f"{owner}.{name} must have {n} components, got {values!r}")
    return tuple(check_number(owner, f"{name}[{i}]", v, rng) for i, v in enumerate(values))
