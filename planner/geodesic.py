"""The geodesic distance to the goal around tall obstacles, on a coarse raster.

:meth:`planner.foothold_validity.ObstacleMap.geodesic` caches it per goal; the A* planner's
heuristic and path heading read it. A cell is blocked when its centre is closer than
:data:`MIDPOINT_CLEARANCE_M` (or :data:`UPPER_BODY_RADIUS_M` for what reaches the arms)
to an obstacle that neither a foothold nor a swing can pass; paths are 16-connected, at
most :data:`GEODESIC_STRETCH` times the straight distance in free space. Positions world
[m].
"""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph

from planner.sole_geometry import points_shape_distance
from planner.step_over import MAX_SWING_SOLE_HEIGHT_M

FOOTHOLD_COLUMN_HEIGHT_M = 0.505  # ankle 0.085 m + shank 0.42 m above the sole [m]
# The point between the feet stays about this far from a wall it walks along: half the
# nominal width 0.095 m + half a sole 0.06 m + the sole margin 0.02 m + 0.025 m for the swing.
MIDPOINT_CLEARANCE_M = 0.2
# Upper body: the arms hang 0.23 m + 0.045 m (forearm capsule) to each side of the body
# axis, which stands over the point between the feet, and swing (angular momentum
# compensation) and sway with the walk: with 10 cm for that, the point keeps this far from
# anything that reaches up to the thighs and arms (an obstacle whose top is above
# UPPER_BODY_LOW_M, the knees' height while walking). 0.3 m let the forearms clip posts in
# MuJoCo; with 0.6 m instead of the knee height a thigh hit the 0.6 m box of
# paper_experiment.
UPPER_BODY_RADIUS_M = 0.38
UPPER_BODY_LOW_M = 0.45
# The 16-connected geodesic is at most this much longer than the straight distance.
GEODESIC_STRETCH = 1.028


def geodesic_raster(shapes, origin, shape_cells, raster_cell_m, goal_xy, cell_m) -> np.ndarray:
    """(nx, ny) shortest path lengths [m] from every ``cell_m`` cell (origin ``origin``
    (2,), covering ``shape_cells`` cells of ``raster_cell_m``) to the goal's cell around the
    ``shapes`` (:class:`planner.sole_geometry.ObstacleShape`); inf where cut off."""
    nx = int(math.ceil(shape_cells[0] * raster_cell_m / cell_m))
    ny = int(math.ceil(shape_cells[1] * raster_cell_m / cell_m))
    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    centres = origin + (np.stack([ii.ravel(), jj.ravel()], 1) + 0.5) * cell_m
    blocked = np.zeros(nx * ny, dtype=bool)
    for shape in shapes:
        if shape.z_low >= FOOTHOLD_COLUMN_HEIGHT_M or shape.z_high <= MAX_SWING_SOLE_HEIGHT_M:
            continue
        # the upper body's corridor around what reaches the arms (see upper_body_free)
        reach = MIDPOINT_CLEARANCE_M
        if shape.z_high > UPPER_BODY_LOW_M:
            reach = max(reach, UPPER_BODY_RADIUS_M)
        x0, y0, x1, y1 = shape.bbox
        near = (
            (centres[:, 0] > x0 - reach)
            & (centres[:, 0] < x1 + reach)
            & (centres[:, 1] > y0 - reach)
            & (centres[:, 1] < y1 + reach)
        )
        idx = np.flatnonzero(near)
        if len(idx):
            blocked[idx] |= points_shape_distance(centres[idx], shape) < reach
    blocked = blocked.reshape(nx, ny)
    index = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, weights = [], [], []
    # Moves (di, dj) and the cells they pass through besides their ends.
    moves = {
        (1, 0): (),
        (0, 1): (),
        (1, 1): (),
        (1, -1): (),
        (1, 2): ((0, 1), (1, 1)),
        (2, 1): ((1, 0), (1, 1)),
        (2, -1): ((1, 0), (1, -1)),
        (1, -2): ((0, -1), (1, -1)),
    }
    for (di, dj), via in moves.items():
        j0, j1 = max(0, -dj), ny - max(0, dj)  # source columns with the target inside

        def window(oi: int, oj: int, di=di, j0=j0, j1=j1) -> np.ndarray:
            return blocked[oi : nx - di + oi, j0 + oj : j1 + oj]

        bad = window(0, 0) | window(di, dj)
        for oi, oj in via:
            bad = bad | window(oi, oj)
        a = index[0 : nx - di, j0:j1][~bad]
        b = index[di:nx, j0 + dj : j1 + dj][~bad]
        rows.append(a)
        cols.append(b)
        weights.append(np.full(len(a), math.hypot(di, dj) * cell_m))
    graph = sparse.coo_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
        shape=(nx * ny, nx * ny),
    ).tocsr()
    gi = int(np.clip((goal_xy[0] - origin[0]) // cell_m, 0, nx - 1))
    gj = int(np.clip((goal_xy[1] - origin[1]) // cell_m, 0, ny - 1))
    dist = csgraph.dijkstra(graph, directed=False, indices=int(index[gi, gj]))
    dist = dist.reshape(nx, ny)
    return dist


__all__ = [
    "FOOTHOLD_COLUMN_HEIGHT_M",
    "GEODESIC_STRETCH",
    "MIDPOINT_CLEARANCE_M",
    "UPPER_BODY_LOW_M",
    "UPPER_BODY_RADIUS_M",
    "geodesic_raster",
]
