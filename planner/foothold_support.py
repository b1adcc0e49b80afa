"""What a sole stands on: the floor or one walkable top, fully, with an edge margin.

A foothold is *supported* when the whole sole rectangle (:data:`SOLE_BACK_M` behind to
:data:`SOLE_FRONT_M` ahead of the sole frame, :data:`SOLE_WIDTH_M` wide), grown by
:data:`EDGE_MARGIN_M` on every side, lies on one height: every point of it on the same
walkable top (`scenes.surfaces`), or none of it over any walkable top (the floor, z = 0).
A sole that would hang over a top's edge, or stand half on it, is not supported: this
testbed asks for full support, not a minimum supported area (Lola's soles have no toe
joint to stand on an edge with, and the stabiliser's ankle torques assume a flat, full
contact).

The test samples the grown rectangle on a :data:`SAMPLES_PER_SIDE` x
:data:`SAMPLES_PER_SIDE` grid (its corners, edges' midpoints and centre for 3). For one
walkable box (a convex top) the corners decide exactly; the inner samples catch the gap
between two tops of the same height that a sole spans (two stair flights sharing a
landing). Positions world [m], yaws [rad].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from planner.step_over import SOLE_BACK_M, SOLE_FRONT_M, SOLE_WIDTH_M
from scenes import Obstacle
from scenes.surfaces import surface_height_m, walkable_tops

#: Margin [m] between the sole's edges and every edge of the top it stands on.
EDGE_MARGIN_M = 0.02
#: Samples along each side of the grown sole rectangle.
SAMPLES_PER_SIDE = 3
#: Two sample heights closer than this [m] are the same surface.
SAME_HEIGHT_M = 1e-9


def sole_samples(x_m: float, y_m: float, yaw_rad: float, margin_m: float = EDGE_MARGIN_M):
    """The sample points (n, 2) of the sole rectangle at the sole frame (x, y, yaw), grown
    by `margin_m`, world [m]."""
    along = np.linspace(-SOLE_BACK_M - margin_m, SOLE_FRONT_M + margin_m, SAMPLES_PER_SIDE)
    half = 0.5 * SOLE_WIDTH_M + margin_m
    across = np.linspace(-half, half, SAMPLES_PER_SIDE)
    a, b = (v.ravel() for v in np.meshgrid(along, across))
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.column_stack([x_m + c * a - s * b, y_m + s * a + c * b])


def support_heights_m(obstacles: Sequence[Obstacle], x_m: float, y_m: float, yaw_rad: float):
    """The surface height under each sample of the sole at (x, y, yaw) [m] (`sole_samples`)."""
    tops = walkable_tops(obstacles)
    return np.array([surface_height_m(tops, px, py) for px, py in sole_samples(x_m, y_m, yaw_rad)])


def support_height_m(
    obstacles: Sequence[Obstacle], x_m: float, y_m: float, yaw_rad: float
) -> float | None:
    """The height [m] the sole at (x, y, yaw) stands at when it is supported (module
    docstring): a walkable top's or the floor's 0; None when it is not."""
    heights = support_heights_m(obstacles, x_m, y_m, yaw_rad)
    if float(np.ptp(heights)) > SAME_HEIGHT_M:
        return None
    return float(heights[0])
