"""Compiled glue of one A* expansion (:meth:`planner.astar_search.Search._expand`).

An expansion turns some 95 candidate steps into a few dozen priced children. The checks
(:func:`planner.footprint_kernels.placeable_steps`) and the prices
(:func:`planner.astar_cost_kernel.child_costs`) were compiled already; what was left between
them in numpy (the candidates' footholds, the gathers by index, the nominal swings' validity,
the shortest step over, the sole centres, the side-by-side test, the goal's distance test,
the children's keys and priorities) was some sixty array operations of a microsecond each on
arrays of a few dozen: more than half an expansion. Here the same arithmetic runs in the
same order, one loop per candidate (numba: the project's kernels are compiled with it
already, as wheels without a compiler at install time, and its loops on float64 do IEEE
arithmetic without contraction, so every value equals the numpy formulation's to the bit;
``tests/test_expansion_kernel.py`` compares them).

:func:`placed_candidates` gives the candidates' footholds and which can be placed;
:func:`priced_children` the valid children of the placed ones, their costs, closed-set
keys and heuristics. Positions are
world [m], yaws [rad], costs dimensionless. ``np.cos``/``np.sin`` of the candidates' yaws
stay with numpy (its SIMD trigonometry may differ from libm's in the last bit on some CPUs;
the plans depend on them).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.astar_cost_kernel import child_costs
from planner.footprint_kernels import placeable_steps


@njit(cache=True, nogil=True)
def placed_candidates(stance, cand, lift, line, z_line, checks, maps, p):
    """Fill the candidates' sole frames (cx, cy) (``cand`` rows 3, 4) from the stance sole
    frame ``stance`` = (x, y, yaw, cos yaw, sin yaw) by (fwd, lat) (rows 0, 1) in its frame,
    and :func:`~planner.footprint_kernels.placeable_steps` of them (their yaws and cos/sin in
    rows 5-7): (indices (q,), hits (q, m), whether any nominal swing meets an obstacle)."""
    x, y, c, s = stance[0], stance[1], stance[3], stance[4]
    for i in range(cand.shape[1]):
        cand[3, i] = x + c * cand[0, i] - s * cand[1, i]
        cand[4, i] = y + s * cand[0, i] + c * cand[1, i]
    idx, hits = placeable_steps(
        stance, cand[3], cand[4], cand[5], cand[6], cand[7], lift, line, z_line, checks, maps, p
    )
    return idx, hits, hits.any()


@njit(cache=True, nogil=True)
def _shortest_over(valid, only_over, fwd):
    """:func:`planner.astar_swing.shortest_step_overs` in place."""
    count, lowest = 0, math.inf
    for i in range(valid.shape[0]):
        if valid[i] and only_over[i]:
            count += 1
            lowest = min(lowest, fwd[i])
    if count > 1:
        for i in range(valid.shape[0]):
            if valid[i] and only_over[i] and fwd[i] > lowest + 1e-9:
                valid[i] = False


@njit(cache=True, nogil=True)
def priced_children(cand, idx, swings, has_swings, stance, consts, w, rasters):
    """The valid children of the placed candidates ``idx`` (q,) and their prices: (cx, cy,
    cyaw, cost, dz, dy, closes, h) (n,), as :meth:`planner.astar_search.Search._expand`,
    and their bounds (min cx, max cx, min cy, max cy) (4,) [m] (infinite when none), and
    their closed-set keys, wrapped yaws and popped heuristics (:func:`_keys`).

    ``cand`` = (fwd, lat, turn, cx, cy, cyaw, cos, sin, only_over as 0/1) (9, k) the
    candidates; ``swings`` = (valid, dz, dy, over_cost) (4, q) of the placed ones when
    ``has_swings`` (some nominal swing met an obstacle, :meth:`Search._swings`), else the
    nominal swing (valid unless only a step over, dz ``consts[0]``, dy 0, no over cost).
    ``stance`` = (x, y); ``consts`` = (nominal dz, sole centre forward, side, nominal width,
    side-by-side tolerance, goal x, goal y, goal distance tolerance [m], the keys' cells [m,
    rad]). ``closes`` is the
    side-by-side test and the goal's distance test (1 nm to spare); the caller's
    ``goal_reached`` decides the rest."""
    q = idx.shape[0]
    valid = np.empty(q, dtype=np.bool_)
    only = np.empty(q, dtype=np.bool_)
    fwd_q = np.empty(q)
    for j in range(q):
        i = idx[j]
        only[j] = cand[8, i] > 0.0
        fwd_q[j] = cand[0, i]
        valid[j] = swings[0, j] > 0.0 if has_swings else not only[j]
    _shortest_over(valid, only, fwd_q)
    n = 0
    for j in range(q):
        if valid[j]:
            n += 1
    sel = np.empty((10, n))
    over = np.empty(n)
    r = 0
    for j in range(q):
        if not valid[j]:
            continue
        i = idx[j]
        for a in range(8):
            sel[a, r] = cand[a, i]
        sel[8, r] = swings[1, j] if has_swings else consts[0]
        sel[9, r] = swings[2, j] if has_swings else 0.0
        over[r] = swings[3, j] if has_swings else 0.0
        r += 1
    fwd, lat, turn, cx, cy, cyaw, cos_f, sin_f = (
        sel[0], sel[1], sel[2], sel[3], sel[4], sel[5], sel[6], sel[7]
    )
    forward = consts[1]
    scx, scy = np.empty(n), np.empty(n)
    for r in range(n):
        scx[r] = cx[r] + forward * cos_f[r]
        scy[r] = cy[r] + forward * sin_f[r]
    cost, h = child_costs(fwd, lat, turn, cx, cy, cyaw, sin_f, cos_f, scx, scy, over, w, rasters)
    side, nominal, tol = consts[2], consts[3], consts[4]
    gx, gy, near = consts[5], consts[6], consts[7] + 1e-9
    x, y = stance[0], stance[1]
    closes = np.empty(n, dtype=np.bool_)
    for r in range(n):
        closes[r] = (
            abs(fwd[r]) < tol and abs(side * lat[r] - nominal) < tol and abs(turn[r]) < tol
            and math.hypot(0.5 * (x + cx[r]) - gx, 0.5 * (y + cy[r]) - gy) <= near
        )  # fmt: skip
    bounds = np.array([math.inf, -math.inf, math.inf, -math.inf])
    for r in range(n):
        bounds[0], bounds[1] = min(bounds[0], cx[r]), max(bounds[1], cx[r])
        bounds[2], bounds[3] = min(bounds[2], cy[r]), max(bounds[3], cy[r])
    dz, dy = sel[8].copy(), sel[9].copy()
    kx, ky, kyaw, yaw, pop_h = _keys(cx, cy, cyaw, consts[8], consts[9], w, rasters)
    return cx.copy(), cy.copy(), cyaw.copy(), cost, dz, dy, closes, h, bounds, kx, ky, kyaw, \
        yaw, pop_h  # fmt: skip


@njit(cache=True, nogil=True)
def _keys(cx, cy, cyaw, r, a, w, rasters):
    """Of n children, what :meth:`planner.astar_search.Search._push_children` pushes besides
    the path costs: the key's cells round(cx / r), round(cy / r), round(yaw / a) of the
    wrapped yaw (half to even, as numpy's and Python's round), that yaw, and the heuristic
    the search reads when it pops the child, :meth:`~planner.astar_footsteps.AStarFootsteps.
    heuristic_at` of (cx, cy, yaw) (the same arithmetic; ``w`` and ``rasters`` as
    :func:`~planner.astar_cost_kernel.child_costs`'), each (n,)."""
    n = cx.shape[0]
    yaw, pop_h = np.empty(n), np.empty(n)
    kx, ky, kyaw = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    two_pi = 2.0 * math.pi
    for i in range(n):
        yaw[i] = (cyaw[i] + math.pi) % two_pi - math.pi
        kx[i] = np.int64(np.rint(cx[i] / r))
        ky[i] = np.int64(np.rint(cy[i] / r))
        kyaw[i] = np.int64(np.rint(yaw[i] / a))
        pop_h[i] = _heuristic_at(cx[i], cy[i], yaw[i], w, rasters)
    return kx, ky, kyaw, yaw, pop_h


@njit(cache=True, nogil=True)
def _heuristic_at(x, y, yaw, w, rasters):
    """:meth:`~planner.astar_footsteps.AStarFootsteps.heuristic_at` of the foot on the side
    ``w[15]`` (+1 left) at (x, y, yaw)."""
    half = 0.5 * -w[15] * w[5]  # heuristic_at's side: -1 for the left foot
    mx = x - half * math.sin(yaw)
    my = y + half * math.cos(yaw)
    gx, gy = w[16], w[17]
    d = math.hypot(mx - gx, my - gy)
    if w[19] > 0.0:  # the grid heuristic: ObstacleMap.geodesic_at_point
        geo_flat, geo_raster, cell = rasters[2], rasters[5], w[21]
        nx, ny = int(geo_raster[3]), int(geo_raster[4])
        ix = math.floor((mx - geo_raster[0]) / cell)
        iy = math.floor((my - geo_raster[1]) / cell)
        geo = geo_flat[ix * ny + iy] if 0 <= ix < nx and 0 <= iy < ny else math.inf
        geo = geo / 1.0824 - 2.0 * cell if math.isfinite(geo) else d
        d = max(d, geo)
    turn = abs((yaw - w[18] + math.pi) % (2.0 * math.pi) - math.pi)
    return w[0] + w[14] * max(0.0, d - w[22]) + w[9] * max(0.0, turn - w[23])


__all__ = ["placed_candidates", "priced_children"]
