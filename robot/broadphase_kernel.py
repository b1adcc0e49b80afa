"""Compiled bounding-volume cull of the collision model's pairs (`CollisionModel._broadphase`).

A pair of a selection is a candidate for the exact distance (coal's GJK, about 1 us a pair
through pinocchio's bindings, plus the Python around it) only if two lower bounds of its
distance both come below d_cull:

1. the robot geom's bounding sphere (centre c1, radius r1) against the other geom's cull
   box (centre c2, rotation R2, half sizes h2, swept by r2): with l = R2^T (c1 - c2),
   sum_j max(|l_j| - h2_j, 0)^2 < (r1 + r2 + d_cull)^2 (the pair's threshold);
2. two tight boxes, each swept by a radius (a capsule: its segment and radius; a box: its
   rounded core; a sphere: its centre; an obstacle: its cull box), separated along the 15
   axes of the separating-axis test (the boxes' 6 face normals and the 9 cross products of
   their edges; Gottschalk, Lin and Manocha's OBB test, here measuring the gap instead of
   testing its sign): the largest gap less both radii. The gap along any unit axis is at
   most the boxes' distance, so the bound is a lower bound of the pair's distance.

The first test drops the far pairs cheaply; the second the near ones that the first's
loose spheres keep: the shanks and thighs side by side, the feet beside each other, the
forearms beside the trunk (at home 23 of 41 self pairs passed the first test alone, each
more than d_cull apart).

Both bounds are lower bounds, so a dropped pair is at least d_cull away and no distance,
no active pair and no smallest distance (clamped at d_cull) changes; which arithmetic order
the tests use does not matter either (`tests/test_collision_model.py` compares the culled
distances with every pair's). Every input enters through the arguments (numba's cache keeps
module constants compiled in).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: The second test keeps a pair this much beyond d_cull [m]: its bound's rounding (about
#: 1e-16 m) never drops a pair at d_cull (coal's own tolerance is 1e-9 m).
ROUNDING_SLACK_M = 1e-9


@njit(cache=True)
def box_gap(ca, Ra, ha, cb, Rb, hb):
    """The largest gap between two boxes (centres c (3,), rotations R whose columns are the
    box axes, half sizes h (3,)) along the 15 separating axes [m] (<= 0: none separates)."""
    R = np.empty((3, 3))  # a_i . b_j
    A = np.empty((3, 3))
    t = np.empty(3)  # cb - ca in A's frame
    for i in range(3):
        t[i] = (
            (cb[0] - ca[0]) * Ra[0, i] + (cb[1] - ca[1]) * Ra[1, i] + (cb[2] - ca[2]) * Ra[2, i]
        )
        for j in range(3):
            R[i, j] = Ra[0, i] * Rb[0, j] + Ra[1, i] * Rb[1, j] + Ra[2, i] * Rb[2, j]
            A[i, j] = abs(R[i, j])
    best = -np.inf
    for i in range(3):  # A's faces
        gap = abs(t[i]) - ha[i] - (hb[0] * A[i, 0] + hb[1] * A[i, 1] + hb[2] * A[i, 2])
        best = max(best, gap)
    for j in range(3):  # B's faces
        tb = t[0] * R[0, j] + t[1] * R[1, j] + t[2] * R[2, j]
        gap = abs(tb) - hb[j] - (ha[0] * A[0, j] + ha[1] * A[1, j] + ha[2] * A[2, j])
        best = max(best, gap)
    for i in range(3):  # edge i of A against edge j of B: L = a_i x b_j
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            # |L|^2 from the two components L has in A's frame (not 1 - R_ij^2, which
            # cancels for nearly parallel edges and would shorten L, lengthen the gap)
            norm2 = R[i1, j] * R[i1, j] + R[i2, j] * R[i2, j]
            if norm2 < 1e-12:  # parallel edges: the faces' axes cover them
                continue
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            dist = abs(t[i2] * R[i1, j] - t[i1] * R[i2, j])
            ra = ha[i1] * A[i2, j] + ha[i2] * A[i1, j]
            rb = hb[j1] * A[i, j2] + hb[j2] * A[i, j1]
            best = max(best, (dist - ra - rb) / math.sqrt(norm2))
    return best


@njit(cache=True)
def close_pairs(centres, rotations, robot_geoms, placements, geoms, cull_half, threshold,
                box_half, box_radius, d_cull, close):  # fmt: skip
    """Mark in close (ns,) bool the selection's pairs that both tests keep (module
    docstring); returns how many.

    Args:
        centres, rotations: World centre (ngeoms, 3) [m] and rotation (ngeoms, 3, 3) of every
            geom's bounds; the rows of the selection's robot geoms (robot_geoms (r,)) are
            written here from placements, the live view of the geoms' placements
            (`robot.placement_views.placement_view`: per geom its column-major rotation,
            then its translation).
        geoms: Geometry indices of both objects of each pair (2, ns).
        cull_half: Half sizes of each geom's cull box (ngeoms, 3) [m] (robot geoms: zero).
        threshold: Squared centre distance below which a pair passes the first test (ns,)
            [m^2] (-1: never).
        box_half, box_radius: Each geom's tight box (ngeoms, 3) and its radius (ngeoms,) [m].
        d_cull: The distance below which a pair is a candidate [m].
    """
    for r in range(robot_geoms.size):
        g = robot_geoms[r]
        for i in range(3):
            centres[g, i] = placements[g, 9 + i]
            for j in range(3):
                rotations[g, i, j] = placements[g, 3 * j + i]
    n = 0
    for s in range(geoms.shape[1]):
        a, b = geoms[0, s], geoms[1, s]
        dx = centres[a, 0] - centres[b, 0]
        dy = centres[a, 1] - centres[b, 1]
        dz = centres[a, 2] - centres[b, 2]
        Rb = rotations[b]
        d2 = 0.0
        for j in range(3):
            gap = abs(dx * Rb[0, j] + dy * Rb[1, j] + dz * Rb[2, j]) - cull_half[b, j]
            if gap > 0.0:
                d2 += gap * gap
        keep = d2 < threshold[s]
        if keep:
            gap = box_gap(centres[a], rotations[a], box_half[a], centres[b], Rb, box_half[b])
            keep = gap - box_radius[a] - box_radius[b] < d_cull + ROUNDING_SLACK_M
        close[s] = keep
        n += keep
    return n


__all__ = ["close_pairs"]
