"""Compiled step costs and heuristics of the A* expansion (:mod:`planner.astar_search`).

After the checks (:mod:`planner.footprint_kernels`), an expansion prices its valid
children: the base cost (:meth:`planner.astar_footsteps.AStarFootsteps.base_cost`), the turn,
the step over, the clearance (the 2 cm distance field), the deviation from the path heading
(:meth:`planner.foothold_validity.ObstacleMap.path_headings_and_geodesic`, the 5 cm geodesic
raster and its smoothed downhill direction) and the children's heuristics
(:meth:`planner.astar_footsteps.AStarFootsteps.heuristics_mid`). In numpy those are some
sixty operations on arrays of a few dozen children, a fifth of an expansion; here one loop
per child does the same arithmetic in the same order, so the costs are the same to the bit
(``tests/test_astar_cost_kernel.py`` compares them; the search's plans depend on them).

``weights`` packs the configuration (:data:`WEIGHT_NAMES`); ``rasters`` = (clearance (flat,
2 cm), its raster (x0, y0, cell, nx, ny), geodesic, heading x, heading y (flat, the
geodesic's cells), its raster). Positions world [m], yaws [rad], costs dimensionless.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.exceptions import PlanningError

#: The order of :func:`child_costs`' ``weights``.
WEIGHT_NAMES = (
    "step_cost", "comfort_step_m", "long_step_weight", "backward_weight", "width_weight",
    "nominal_width_m", "max_step_length_m", "step_over_cost", "step_over_length_weight",
    "turn_weight", "clearance_weight", "clearance_distance_m", "heading_weight", "goal_blend_m",
    "heuristic_rate", "side", "goal_x", "goal_y", "goal_yaw", "grid_heuristic",
    "geodesic_stretch", "geodesic_cell_m", "goal_tol_m", "goal_tol_rad",
)  # fmt: skip
_W = {name: i for i, name in enumerate(WEIGHT_NAMES)}


@njit(cache=True, nogil=True, inline="always")
def _maximum(a, b):
    """np.maximum of two floats (no NaN here)."""
    return a if a >= b else b


@njit(cache=True, nogil=True, inline="always")
def _minimum(a, b):
    """np.minimum of two floats (no NaN here)."""
    return a if a <= b else b


@njit(cache=True, nogil=True, inline="always")
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, nogil=True)
def child_costs(fwd, lat, turn, cx, cy, cyaw, sin_f, cos_f, scx, scy, over_cost, w, rasters):
    """(cost, heuristic) (k,) of the children (see the module docstring): ``fwd``, ``lat``
    (signed, stance frame), ``turn`` the actions [m, m, rad]; (cx, cy, cyaw) the footholds
    with sin/cos of cyaw; (scx, scy) their soles' centres; ``over_cost`` the step-over
    height term."""
    clear, clear_raster, geo_flat, ux, uy, geo_raster = rasters
    k = fwd.shape[0]
    cost = np.empty(k)
    heur = np.empty(k)
    side, nominal = w[15], w[5]
    half_new = 0.5 * side * nominal
    gx, gy, gyaw = w[16], w[17], w[18]
    grid = w[19] > 0.0
    stretch, gcell, gtol, gtol_rad = w[20], w[21], w[22], w[23]
    cnx, cny = int(clear_raster[3]), int(clear_raster[4])
    gnx, gny = int(geo_raster[3]), int(geo_raster[4])
    for i in range(k):
        f = fwd[i]
        c = w[0] + w[2] * _maximum(f - w[1], 0.0)  # base_cost
        c = c + w[3] * _maximum(-f, 0.0)
        c = c + w[4] * abs(side * lat[i] - nominal)
        beyond = f - w[6]
        over = w[7] + w[8] * beyond if beyond > 1e-9 else 0.0
        c = c + over + 0.0 * turn[i]
        c = c + w[9] * abs(turn[i]) + over_cost[i]
        ix = math.floor((scx[i] - clear_raster[0]) / clear_raster[2])
        iy = math.floor((scy[i] - clear_raster[1]) / clear_raster[2])
        if 0 <= ix < cnx and 0 <= iy < cny:
            clearance = clear[ix * cny + iy]
        else:
            clearance = 10.0
        c = c + w[10] * _maximum(0.0, 1.0 - clearance / w[11])
        # the midpoint of the closed stance beside the new foothold
        mx, my = cx[i] + half_new * sin_f[i], cy[i] - half_new * cos_f[i]
        d_goal = math.hypot(mx - gx, my - gy)
        geo = math.inf
        if w[12] > 0.0 or grid:
            jx = math.floor((mx - geo_raster[0]) / gcell)
            jy = math.floor((my - geo_raster[1]) / gcell)
            inside = 0 <= jx < gnx and 0 <= jy < gny
            jx, jy = min(max(jx, 0), gnx - 1), min(max(jy, 0), gny - 1)
            index = jx * gny + jy
            g = geo_flat[index]
            geo = g if inside else math.inf
            if w[12] > 0.0:  # path_headings_and_geodesic
                ccx = geo_raster[0] + (jx + 0.5) * gcell
                ccy = geo_raster[1] + (jy + 0.5) * gcell
                straight = math.hypot(gx - ccx, gy - ccy)
                detour = 0.0
                if inside and math.isfinite(g):
                    excess = (g - straight) / _maximum(straight, 0.2)
                    detour = _minimum(1.0, _maximum(0.0, (excess - (stretch - 1.0)) / 0.05))
                dx, dy = gx - mx, gy - my
                d = _maximum(math.hypot(dx, dy), 1e-9)
                vx = (1.0 - detour) * dx / d + detour * ux[index]
                vy = (1.0 - detour) * dy / d + detour * uy[index]
                ref = math.atan2(vy, vx)
                if w[13] > 0.0:
                    blend = _minimum(1.0, _maximum(0.0, 1.0 - d_goal / w[13]))
                    ref = ref + blend * _wrap(gyaw - ref)
                c = c + w[12] * abs(_wrap(cyaw[i] - ref))
        cost[i] = c
        d_h = d_goal  # heuristics_mid
        if grid:
            g2 = geo / 1.0824 - 2.0 * gcell if math.isfinite(geo) else d_goal
            d_h = _maximum(d_goal, g2)
        turn_h = abs(_wrap(cyaw[i] - gyaw))
        heur[i] = w[0] + w[14] * _maximum(0.0, d_h - gtol) + w[9] * _maximum(0.0, turn_h - gtol_rad)
    return cost, heur


def pack_weights(**values: float) -> np.ndarray:
    """``weights`` of :func:`child_costs` from keyword values named as :data:`WEIGHT_NAMES`."""
    missing = set(WEIGHT_NAMES) - set(values)
    extra = set(values) - set(WEIGHT_NAMES)
    if missing or extra:
        raise PlanningError(f"weights: missing {sorted(missing)}, unknown {sorted(extra)}")
    out = np.empty(len(WEIGHT_NAMES))
    for name, value in values.items():
        out[_W[name]] = float(value)
    return out


__all__ = ["WEIGHT_NAMES", "child_costs", "pack_weights"]
