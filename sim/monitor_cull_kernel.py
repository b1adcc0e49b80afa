"""The collision monitor's second cull of its self pairs (`CollisionMonitor._candidates`).

The monitor measures a robot x robot pair (MuJoCo's `mj_geomDistance`) when the geoms'
bounding spheres come within the margin (2 mm); the spheres of the long links (shanks,
thighs, forearms) keep some ten pairs a tick that are centimetres apart. Of those, this
keeps the pairs whose tight boxes (a capsule's segment, a box, a sphere's centre, swept by
their radii) also come within the margin by the separating-axis gap
(`robot.broadphase_kernel.box_gap`, a lower bound of the distance): a dropped pair is at
least the margin apart, so it would have been measured at a positive distance and counted
nothing (the monitor's self pairs only count contacts). Pairs with an obstacle keep the
sphere cull: their distances below the clearance range are reported.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numba import njit

from robot.broadphase_kernel import ROUNDING_SLACK_M, box_gap
from robot.collision_geometry import tight_box


def robot_boxes(model: mujoco.MjModel, geoms: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Per robot geom (in `geoms`' order) the half sizes (r, 3) of its tight box in its frame
    and the radius (r,) that sweeps it [m] (`robot.collision_geometry.tight_box`); a geom of
    another type gets its bounding sphere."""
    half, radius = np.zeros((len(geoms), 3)), np.zeros(len(geoms))
    for i, g in enumerate(geoms):
        box = tight_box(model.geom_type[g], model.geom_size[g])
        half[i], radius[i] = box if box is not None else (np.zeros(3), model.geom_rbound[g])
    return half, radius


@njit(cache=True)
def keep_close_self_pairs(found, nx, nr, geoms, geom_xpos, geom_xmat, box_half, box_radius,
                          margin):  # fmt: skip
    """Compact `found` (pair ids j * nx + i, in place) to the pairs that are not self pairs or
    whose tight boxes come within `margin` [m]; returns how many are kept (in order)."""
    n = 0
    for f in found:
        j, i = f // nx, f % nx
        keep = True
        if j < nr:  # robot geom i against robot geom j
            a, b = geoms[i], geoms[j]
            gap = box_gap(geom_xpos[a], geom_xmat[a].reshape(3, 3), box_half[i],
                          geom_xpos[b], geom_xmat[b].reshape(3, 3), box_half[j])  # fmt: skip
            keep = gap - box_radius[i] - box_radius[j] < margin + ROUNDING_SLACK_M
        if keep:
            found[n] = f
            n += 1
    return n


__all__ = ["keep_close_self_pairs", "robot_boxes"]
