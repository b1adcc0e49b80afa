"""Stairs: a flight of steps as walkable boxes (the surface under a point: `scenes.surfaces`).

A flight (scene shape ``stairs``) has ``steps`` rises of ``rise_m`` each. Its first
``steps - 1`` treads are ``run_m`` deep; the top of the last rise is the landing,
``landing_m`` deep. So 4 steps of 0.14 m are three treads at 0.14, 0.28 and 0.42 m and a
landing at 0.56 m; one step is a platform ``landing_m`` deep.

Frames: ``pos = (x, y, 0)`` [m] is the centre of the bottom step's front edge on the floor;
``yaw`` [rad] is the direction of ascent (0: up along +x); ``width_m`` is across it. Each
tread and the landing is a solid box from the floor up to its top (`Stairs.boxes`), so the
flight is an obstacle for every part of the robot and for the swing like any box, and every
top face is walkable (:attr:`scenes.model.Obstacle.walkable`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scenes.exceptions import SceneError
from scenes.limits import (
    ANY_NUMBER,
    MAX_OBSTACLE_SIZE_M,
    MAX_STAIR_RISE_M,
    MAX_STAIRS_STEPS,
    check_number,
    check_vector,
)
from scenes.model import Obstacle

#: The landing's depth [m] when a scene does not give one.
DEFAULT_LANDING_M = 1.0


@dataclass(frozen=True)
class Stairs:
    """One flight of stairs (module docstring).

    Attributes:
        name: Prefix of its boxes' names: ``<name>_step<k>`` (k = 1 .. steps - 1) and
            ``<name>_landing``.
        pos: Centre of the bottom step's front edge on the floor [m], world; z is 0.
        yaw: Direction of ascent about world z [rad].
        steps: Rises, >= 1 (the last one's top is the landing).
        rise_m: Height of each rise [m], in (0, 0.5].
        run_m: Depth of each tread [m], > 0.
        width_m: Width across the ascent [m], > 0.
        landing_m: Depth of the landing [m], > 0.
    """

    name: str
    pos: tuple[float, float, float]
    yaw: float
    steps: int
    rise_m: float
    run_m: float
    width_m: float
    landing_m: float = DEFAULT_LANDING_M

    def __post_init__(self) -> None:
        owner = f"Stairs {self.name!r}"
        set_ = object.__setattr__
        set_(self, "pos", check_vector(owner, "pos", self.pos, 3, ANY_NUMBER))
        if self.pos[2] != 0.0:
            raise SceneError(
                f"{owner}: pos must be on the floor, [x, y, 0], got z = {self.pos[2]!r}"
            )
        set_(self, "yaw", check_number(owner, "yaw", self.yaw, ANY_NUMBER))
        steps = self.steps
        if (
            isinstance(steps, bool)
            or not isinstance(steps, int)
            or not 1 <= steps <= MAX_STAIRS_STEPS
        ):
            raise SceneError(
                f"{owner}: steps must be a whole number from 1 to {MAX_STAIRS_STEPS}, got {steps!r}"
            )
        for name in ("rise_m", "run_m", "width_m", "landing_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise SceneError(f"{owner}.{name} must be a number, got {value!r}")
            if not (math.isfinite(value) and value > 0.0):
                raise SceneError(f"{owner}.{name} must be > 0 m, got {value!r}")
            set_(self, name, float(value))
        if self.rise_m > MAX_STAIR_RISE_M:
            raise SceneError(
                f"{owner}.rise_m must be <= {MAX_STAIR_RISE_M:g} m, got {self.rise_m!r}"
            )
        for what, size in (
            ("depth", self.depth_m),
            ("width", self.width_m),
            ("height", self.height_m),
        ):
            if size > MAX_OBSTACLE_SIZE_M:
                raise SceneError(
                    f"{owner}: its {what} is {size:g} m, over the {MAX_OBSTACLE_SIZE_M:g} m "
                    "limit of an obstacle"
                )

    @property
    def depth_m(self) -> float:
        """From the bottom front edge to the landing's back edge [m]."""
        return (self.steps - 1) * self.run_m + self.landing_m

    @property
    def height_m(self) -> float:
        """The landing's height above the floor [m]."""
        return self.steps * self.rise_m

    def boxes(self) -> tuple[Obstacle, ...]:
        """The treads and the landing as walkable boxes from the floor to their tops."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x0, y0, _ = self.pos
        out = []
        for k in range(1, self.steps + 1):
            landing = k == self.steps
            depth = self.landing_m if landing else self.run_m
            along = (k - 1) * self.run_m + 0.5 * depth  # the box centre, from the front edge
            top = k * self.rise_m
            out.append(
                Obstacle(
                    name=f"{self.name}_landing" if landing else f"{self.name}_step{k}",
                    shape="box",
                    pos=(x0 + c * along, y0 + s * along, 0.5 * top),
                    yaw=self.yaw,
                    size=(depth, self.width_m, top),
                    walkable=True,
                )
            )
        return tuple(out)
