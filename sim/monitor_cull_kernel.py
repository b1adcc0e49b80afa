"""The collision monitor's cull (`CollisionMonitor._candidates`): which pairs it measures.

One compiled call per tick (:func:`cull_pairs`) reads the squared distances of the geom
centres and returns the pairs to measure: those whose bounding spheres come within their
cull distance and whose tight boxes (below) do too, then the floor pairs; it also leaves
per obstacle the lower bound of its distance that the monitor reports beyond its
clearance range. As a dozen numpy calls these were a tenth of a simulated control period.

The monitor measures a robot x robot pair (MuJoCo's `mj_geomDistance`) when the geoms'
bounding spheres come within the margin (2 mm), and a robot x obstacle pair within the
clearance range (10 cm); the spheres of the long links (shanks, thighs, forearms) keep
some ten self pairs a tick that are centimetres apart, and near an obstacle most of a
leg's pairs with it. Of those, the cull keeps the pairs whose tight boxes (a capsule's
segment, a box, a sphere's centre, a cylinder's box, swept by their radii; a mesh: its
bounding sphere) also come within that reach by the separating-axis gap
(`robot.broadphase_kernel.box_gap`, a lower bound of the distance). A dropped pair is at
least its reach apart, so it is accounted exactly as its measurement would have been: a
self pair counts only contacts (none); an obstacle pair's distance, capped at the
clearance range by `mj_geomDistance`, would be the range itself, so the obstacle's bound
is lowered to the range (which the monitor's tick clearance, the bound raised to the
range, then is). `tests/test_collision_monitor.py` compares the monitor's clearances and
contacts with the tight test on and off, bit for bit.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numba import njit

from robot.broadphase_kernel import ROUNDING_SLACK_M, box_gap
from robot.collision_geometry import tight_box


def geom_boxes(model: mujoco.MjModel, geoms: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Per geom (in `geoms`' order) the half sizes (n, 3) of its tight box in its frame and
    the radius (n,) that sweeps it [m]: a robot primitive's `robot.collision_geometry.tight_box`,
    a cylinder's box (radius, radius, half height); any other geom (a mesh) its bounding
    sphere about its frame."""
    half, radius = np.zeros((len(geoms), 3)), np.zeros(len(geoms))
    for i, g in enumerate(geoms):
        kind, size = model.geom_type[g], model.geom_size[g]
        box = tight_box(kind, size)
        if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            box = np.array([size[0], size[0], size[1]], dtype=float), 0.0
        half[i], radius[i] = box if box is not None else (np.zeros(3), model.geom_rbound[g])
    return half, radius


@njit(cache=True)
def cull_pairs(gram, cull2, rsum, nr, geoms, geom_xpos, geom_xmat, box_half, box_radius,
               self_reach_m, obstacle_reach_m, range_m, tight, floor_normal, floor_cull, out,
               obstacle_gap):  # fmt: skip
    """The pairs to measure this tick, into `out`; returns how many.

    Args:
        gram: (nx, nx) Gram matrix x x^T of the geom centres (robot geoms, then obstacles).
        cull2: (nx, nx) squared centre distance below which pair (j, i) is a candidate
            (-inf: not a pair); rsum: (nx, nx) the two bounding radii's sum [m].
        nr: Robot geoms (the first nr of x); geoms: the MuJoCo ids (nx,) of x.
        geom_xpos, geom_xmat: MuJoCo's geom poses of the tick.
        box_half, box_radius: The geoms' tight boxes (:func:`geom_boxes`, (nx, 3), (nx,)).
        self_reach_m, obstacle_reach_m: The reach [m] of a self pair's and of an obstacle
            pair's tight test; range_m: what an obstacle pair's measurement returns beyond
            it (the clearance range, mj_geomDistance's distmax); tight: False keeps every
            pair the spheres pass.
        floor_normal, floor_cull: The floor plane's normal (3,) and per robot geom the centre
            height below which its floor pair is measured (-inf: never).
        out: (nx * nx + nr,) ids of the pairs (j * nx + i; floor pair of geom i:
            nx * nx + i), in ascending order.
        obstacle_gap: (nx - nr,) per obstacle the smallest bounding-sphere gap [m], lowered to
            range_m where the tight test dropped one of its pairs (NaN stays).

    The squared distances are numpy's |a|^2 + |b|^2 - 2 a.b in numpy's order of operations,
    so that the candidates and the gaps are those of the numpy formulation to the bit.
    """
    nx = gram.shape[0]
    n = 0
    for j in range(nx):
        sq_j = gram[j, j]
        if j >= nr:
            obstacle_gap[j - nr] = np.inf
        for i in range(j if j < nr else nr):
            d2 = gram[j, i] * -2.0 + sq_j + gram[i, i]
            if j >= nr:
                gap = np.sqrt(max(d2, 0.0)) - rsum[j, i]
                if gap < obstacle_gap[j - nr] or gap != gap:  # NaN stays, as numpy's min
                    obstacle_gap[j - nr] = gap
            if not d2 < cull2[j, i]:
                continue
            if tight:
                a, b = geoms[i], geoms[j]
                gap = box_gap(geom_xpos[a], geom_xmat[a].reshape(3, 3), box_half[i],
                              geom_xpos[b], geom_xmat[b].reshape(3, 3), box_half[j])  # fmt: skip
                reach = self_reach_m if j < nr else obstacle_reach_m
                if not gap - box_radius[i] - box_radius[j] < reach + ROUNDING_SLACK_M:
                    if j >= nr and range_m < obstacle_gap[j - nr]:
                        obstacle_gap[j - nr] = range_m  # what measuring it would give
                    continue
            out[n] = j * nx + i
            n += 1
    for i in range(nr):
        g = geoms[i]
        height = (geom_xpos[g, 0] * floor_normal[0] + geom_xpos[g, 1] * floor_normal[1]
                  + geom_xpos[g, 2] * floor_normal[2])  # fmt: skip
        if height < floor_cull[i]:
            out[n] = nx * nx + i
            n += 1
    return n


__all__ = ["cull_pairs", "geom_boxes"]
