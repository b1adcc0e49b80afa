"""What a sole stands on: the floor or one walkable top, fully, with an edge margin.

A foothold is *supported* when the sole rectangle (:data:`SOLE_BACK_M` behind to
:data:`SOLE_FRONT_M` ahead of the sole frame, :data:`SOLE_WIDTH_M` wide), grown by
:data:`EDGE_MARGIN_M` on every side, either overlaps no walkable top (it stands on the
floor, z = 0) or lies inside the highest walkable top it overlaps (it stands on that top;
whatever else it overlaps is lower, under that top). A sole that would hang over a top's
edge, stand half on it, or stand on the floor beside a walkable box closer than the margin
is not supported. This testbed asks for full support, not a minimum supported area: Lola's
soles have no toe joint to stand on an edge with, and the stabiliser's ankle torques assume
a flat, full contact. A sole across two tops of the same height (two flights sharing a
landing) is not supported either (conservative).

The tests are exact for the yawed rectangles: overlap by separating axes, containment by
the four corners (a top is convex). Positions world [m], yaws [rad].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from planner.step_over import SOLE_BACK_M, SOLE_FRONT_M, SOLE_WIDTH_M
from scenes import Obstacle
from scenes.surfaces import EDGE_TOLERANCE_M, walkable_tops

#: Margin [m] between the sole's edges and every edge of the top it stands on.
EDGE_MARGIN_M = 0.02


def _frame(yaw_rad: float) -> np.ndarray:
    """The rectangle's axes as rows (2, 2): along and across, world."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, s], [-s, c]])


def grown_sole(x_m: float, y_m: float, yaw_rad: float, margin_m: float = EDGE_MARGIN_M):
    """The sole rectangle at the sole frame (x, y, yaw) grown by `margin_m`: its centre (2,),
    axes (2, 2) as rows (along, across) and half extents (2,), world [m]."""
    axes = _frame(yaw_rad)
    forward = 0.5 * (SOLE_FRONT_M - SOLE_BACK_M)
    centre = np.array([x_m, y_m]) + forward * axes[0]
    half = np.array([0.5 * (SOLE_BACK_M + SOLE_FRONT_M), 0.5 * SOLE_WIDTH_M]) + margin_m
    return centre, axes, half


def _top(obstacle: Obstacle):
    return np.array(obstacle.pos[:2]), _frame(obstacle.yaw), 0.5 * np.array(obstacle.size[:2])


def rectangles_overlap(a, b) -> bool:
    """Whether two rectangles (centre, axes, half extents) share interior points
    (separating axes; touching edges do not overlap)."""
    (ca, ua, ha), (cb, ub, hb) = a, b
    d = cb - ca
    for n in (*ua, *ub):
        ra = float(np.abs(ua @ n) @ ha)
        rb = float(np.abs(ub @ n) @ hb)
        if abs(float(d @ n)) >= ra + rb - EDGE_TOLERANCE_M:
            return False
    return True


def rectangle_inside(inner, outer) -> bool:
    """Whether rectangle `inner` lies inside rectangle `outer` (its four corners do)."""
    (ci, ui, hi), (co, uo, ho) = inner, outer
    signs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=float)
    corners = ci + (signs * hi) @ ui  # (4, 2)
    local = (corners - co) @ uo.T
    return bool(np.all(np.abs(local) <= ho + EDGE_TOLERANCE_M))


def overlapping_tops(
    obstacles: Sequence[Obstacle], x_m: float, y_m: float, yaw_rad: float
) -> tuple[Obstacle, ...]:
    """The walkable tops that the grown sole at (x, y, yaw) overlaps, highest first."""
    sole = grown_sole(x_m, y_m, yaw_rad)
    tops = [o for o in walkable_tops(obstacles) if rectangles_overlap(sole, _top(o))]
    return tuple(sorted(tops, key=lambda o: -o.top_z_m))


def support_height_m(
    obstacles: Sequence[Obstacle], x_m: float, y_m: float, yaw_rad: float
) -> float | None:
    """The height [m] the sole at (x, y, yaw) stands at when it is supported (module
    docstring): the floor's 0 or a walkable top's; None when it is not."""
    tops = overlapping_tops(obstacles, x_m, y_m, yaw_rad)
    if not tops:
        return 0.0
    if rectangle_inside(grown_sole(x_m, y_m, yaw_rad), _top(tops[0])):
        return float(tops[0].top_z_m)
    return None
