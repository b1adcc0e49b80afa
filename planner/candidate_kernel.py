"""Compiled candidate steps of one A* expansion (:meth:`planner.astar_search.Search._candidates`).

An expansion's candidates are the action set (fixed per side and per "far from obstacles")
and the nominal steps (:meth:`~planner.astar_search.Search._nominal`: the midpoint advances
along the path heading, :meth:`planner.foothold_validity.ObstacleMap.path_heading_at`
turned towards the goal yaw near it). In Python those were some forty float operations,
two raster look-ups and the arrays' assembly: a fifth of an expansion once the rest was
compiled (:mod:`planner.expansion_kernel`). :func:`candidate_steps` does the same arithmetic
in the same order (libm's sin, cos, atan2 and hypot, as CPython's ``math`` and numpy's
scalars call them); the distance to the goal comes in from Python (CPython's
``math.hypot`` is its own algorithm, not libm's). ``tests/test_candidate_kernel.py``
compares it with the Python formulation to the bit.

``limits`` = (nominal width, max inward turn, max turn, max step length, max width, min
width) [m, rad]; ``state`` = (x, y, yaw, side, m0x, m0y, to_goal) (the stance sole frame,
the side of the new foot, the closed stance's midpoint and its distance to the goal [m]);
``goal`` = (x, y, yaw, goal_blend_m, nominal_actions, stretch); ``rasters`` as
:func:`planner.astar_cost_kernel.child_costs`' (the geodesic, its headings, their raster).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, nogil=True)
def path_heading(mx, my, goal, rasters):
    """:meth:`~planner.astar_search.Search._reference_heading_at` of the midpoint (mx, my)
    (:meth:`~planner.foothold_validity.ObstacleMap.path_heading_at` and the goal blend)."""
    geo_flat, ux, uy, geo_raster = rasters[2], rasters[3], rasters[4], rasters[5]
    gx, gy, gyaw, blend_m, stretch = goal[0], goal[1], goal[2], goal[3], goal[5]
    cell, nx, ny = geo_raster[2], int(geo_raster[3]), int(geo_raster[4])
    ix = math.floor((mx - geo_raster[0]) / cell)
    iy = math.floor((my - geo_raster[1]) / cell)
    inside = 0 <= ix < nx and 0 <= iy < ny
    ix, iy = min(max(ix, 0), nx - 1), min(max(iy, 0), ny - 1)
    index = ix * ny + iy
    geo = geo_flat[index]
    cx = geo_raster[0] + (ix + 0.5) * cell
    cy = geo_raster[1] + (iy + 0.5) * cell
    straight = math.hypot(gx - cx, gy - cy)
    detour = 0.0
    if inside and math.isfinite(geo):
        excess = (geo - straight) / max(straight, 0.2)
        detour = min(1.0, max(0.0, (excess - (stretch - 1.0)) / 0.05))
    dx, dy = gx - mx, gy - my
    d = max(math.hypot(dx, dy), 1e-9)
    vx = (1.0 - detour) * dx / d + detour * ux[index]
    vy = (1.0 - detour) * dy / d + detour * uy[index]
    ref = math.atan2(vy, vx)
    if blend_m > 0.0:
        dg = math.hypot(mx - gx, my - gy)
        blend = min(1.0, max(0.0, 1.0 - dg / blend_m))
        ref = ref + blend * _wrap(gyaw - ref)
    return ref


@njit(cache=True, nogil=True)
def nominal_steps(state, limits, goal, rasters, out):
    """:meth:`~planner.astar_search.Search._nominal` into ``out`` (3, 2) (forward, left,
    turn per step); returns how many (0 to 2)."""
    yaw, side, m0x, m0y, to_goal = state[2], state[3], state[4], state[5], state[6]
    width, inward, turn, step, max_w, min_w = (
        limits[0], limits[1], limits[2], limits[3], limits[4], limits[5]
    )
    half = 0.5 * side * width
    ref = path_heading(m0x, m0y, goal, rasters)
    shrink = 1.0 - 1e-6
    if side > 0:
        lo, hi = -inward * shrink, turn * shrink
    else:
        lo, hi = -turn * shrink, inward * shrink
    dpsi = min(max(_wrap(ref - yaw), lo), hi)
    phi = 0.5 * dpsi
    a, b = -half * math.sin(dpsi), math.cos(phi)
    e = 0.5 * width * (1.0 + math.cos(dpsi))
    q = side * math.sin(phi)
    longest = (step * shrink - a) / b
    if q > 1e-12:
        longest = min(longest, (max_w * shrink - e) / q)
    elif q < -1e-12:
        longest = min(longest, (e - min_w / shrink) / -q)
    if longest <= 1e-3 or e < min_w:
        return 0
    n = 1
    out[0, 0] = longest
    if to_goal < longest - 1e-3:
        out[0, 1] = to_goal
        n = 2
    for j in range(n):
        length = out[0, j]
        out[0, j] = a + b * length
        out[1, j] = side * (e + q * length)
        out[2, j] = dpsi
    return n


@njit(cache=True, nogil=True)
def candidate_steps(template, state, limits, goal, rasters, snap):
    """``cand`` (9, k) of :func:`planner.expansion_kernel.priced_children` without the
    cos/sin rows (6, 7; numpy's): the action set ``template`` (9, n) (forward, lateral,
    turn and only-over filled), the nominal steps (when ``goal[4]``) and the exact goal
    foothold ``snap`` (forward, lateral, turn; empty: none), their yaws (row 5)."""
    extra = np.empty((3, 2))
    m = nominal_steps(state, limits, goal, rasters, extra) if goal[4] > 0.0 else 0
    n = template.shape[1]
    k = n + m + (1 if snap.shape[0] > 0 else 0)
    cand = np.zeros((9, k))
    cand[:, :n] = template
    for j in range(m):
        cand[0, n + j], cand[1, n + j], cand[2, n + j] = extra[0, j], extra[1, j], extra[2, j]
    if snap.shape[0] > 0:
        cand[0, k - 1], cand[1, k - 1], cand[2, k - 1] = snap[0], snap[1], snap[2]
    yaw = state[2]
    for i in range(k):
        cand[5, i] = yaw + cand[2, i]
    return cand


__all__ = ["candidate_steps", "nominal_steps", "path_heading"]
