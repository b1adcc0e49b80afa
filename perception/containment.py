"""Which points an obstacle's volume contains, and the volume itself.

Used to check that a fitted volume never under-approximates its points (every point
inside to 1e-9 m) and to compare fitted and true volumes. Frames as in `scenes.Obstacle`:
a box's ``size`` is along its yawed axes, a cylinder's or capsule's ``axis`` is rotated by
``yaw`` into the world.
"""

from __future__ import annotations

import math

import numpy as np

from perception.cloud_filters import check_points
from perception.exceptions import PerceptionError
from perception.linalg3 import dot3
from scenes.model import Obstacle

#: Shapes with a volume here (a mesh has none: the fit never makes one).
VOLUME_SHAPES = ("box", "cylinder", "capsule", "sphere")


def _unsupported(obstacle: Obstacle) -> PerceptionError:
    return PerceptionError(
        f"obstacle {obstacle.name!r} is a {obstacle.shape}; supported shapes: {VOLUME_SHAPES}"
    )


def outside_distance_m(obstacle: Obstacle, points_m: np.ndarray) -> np.ndarray:
    """How far each point lies outside the volume [m], <= 0 inside (for a box the largest
    per-axis excess, for round bodies the exact distance minus the radius). # (N,)"""
    points = check_points(points_m)
    rel = points - np.array(obstacle.pos)
    if obstacle.shape == "box":
        c, s = math.cos(obstacle.yaw), math.sin(obstacle.yaw)
        local = np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1],
                                 rel[:, 2]])
        return np.max(np.abs(local) - 0.5 * np.array(obstacle.size), axis=1)
    if obstacle.shape == "sphere":
        return np.linalg.norm(rel, axis=1) - obstacle.radius
    if obstacle.shape in ("cylinder", "capsule"):
        axis = obstacle.axis_world()
        t = dot3(rel, axis)
        radial = np.linalg.norm(rel - np.outer(t, axis), axis=1)
        half = 0.5 * obstacle.length
        if obstacle.shape == "cylinder":
            return np.maximum(radial - obstacle.radius, np.abs(t) - half)
        along = np.clip(t, -half, half)
        return np.linalg.norm(rel - np.outer(along, axis), axis=1) - obstacle.radius
    raise _unsupported(obstacle)


def points_inside(obstacle: Obstacle, points_m: np.ndarray, tolerance_m: float = 1e-9):
    """Whether each point lies inside the volume, to ``tolerance_m``. # (N,) bool"""
    return outside_distance_m(obstacle, points_m) <= tolerance_m


def volume_m3(obstacle: Obstacle) -> float:
    """The obstacle's volume [m^3]."""
    if obstacle.shape == "box":
        return float(np.prod(obstacle.size))
    if obstacle.shape == "sphere":
        return 4.0 / 3.0 * math.pi * obstacle.radius**3
    if obstacle.shape == "cylinder":
        return math.pi * obstacle.radius**2 * obstacle.length
    if obstacle.shape == "capsule":
        r = obstacle.radius
        return math.pi * r * r * obstacle.length + 4.0 / 3.0 * math.pi * r**3
    raise _unsupported(obstacle)
