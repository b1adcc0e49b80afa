"""The walkable surfaces of a scene: what stands under a point.

A surface is the top face of a walkable box (:attr:`scenes.model.Obstacle.walkable`; the
treads and landings of `scenes.stairs.Stairs`), a yawed rectangle at the box's top height.
The floor (z = 0) is walkable everywhere else.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from scenes.model import Obstacle, Scene

#: Points this close to a top face's edge [m] count as on it (rounding of yawed frames).
EDGE_TOLERANCE_M = 1e-9


def walkable_tops(obstacles: Iterable[Obstacle]) -> tuple[Obstacle, ...]:
    """The walkable boxes among `obstacles`, in their order."""
    return tuple(o for o in obstacles if o.walkable)


def on_top(obstacle: Obstacle, x_m: float, y_m: float) -> bool:
    """Whether the world point (x, y) [m] lies on the box's top face (seen from above)."""
    dx, dy = x_m - obstacle.pos[0], y_m - obstacle.pos[1]
    c, s = math.cos(obstacle.yaw), math.sin(obstacle.yaw)
    along, across = c * dx + s * dy, -s * dx + c * dy
    half_x, half_y = 0.5 * obstacle.size[0], 0.5 * obstacle.size[1]
    return abs(along) <= half_x + EDGE_TOLERANCE_M and abs(across) <= half_y + EDGE_TOLERANCE_M


def surface_height_m(obstacles: Iterable[Obstacle], x_m: float, y_m: float) -> float:
    """Height [m] of the highest walkable top under the world point (x, y), else the
    floor's, 0."""
    tops = [o.top_z_m for o in walkable_tops(obstacles) if on_top(o, x_m, y_m)]
    return max(tops, default=0.0)


def goal_height_m(scene: Scene) -> float:
    """Height of the scene's goal pose [m]: the walkable surface under it, else the floor."""
    return surface_height_m(scene.obstacles, scene.goal.x, scene.goal.y)
