"""Compiled raised-swing design of the A* expansion (:func:`planner.astar_swing.raise_swings`).

Where a candidate step's nominal swing meets low obstacles, the planner reads each
obstacle's extent along the foot's strip (:func:`planner.astar_swing.strip_interval`),
rejects oblique crossings of elongated obstacles, and designs the swing over them
(:func:`planner.step_over.design_step_over_batch`: for every dy candidate, the lowest dz
whose swing profile keeps the sole above every obstacle it passes). In numpy that is
arrays of (steps x 25 dy candidates x 101 profile samples x obstacles) per expansion,
about a third of a step-over course's search; here one loop per step, obstacle and
candidate does the same arithmetic in the same order, so dz and dy are the same to the
bit (``tests/test_step_over_kernel.py``); the search's plans depend on them.

Positions world [m]; ``shapes`` is the map's :class:`planner.footprint_kernels.PackedShapes`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.step_over import (
    BACKWARD_DY_COST,
    DY_CANDIDATES_M,
    LINE_PROFILE,
    MAX_SAGITTAL_RATIO,
    MAX_STEP_OVER_DEPTH_M,
    MAX_STEP_OVER_HEIGHT_M,
    MAX_SWING_SOLE_HEIGHT_M,
    SAGITTAL_PROFILE,
    SOLE_BACK_M,
    SOLE_FRONT_M,
    SOLE_MARGIN_M,
    STEP_OVER_CLEARANCE_M,
    STEP_OVER_MARGIN_M,
    VERTICAL_PEAK,
    VERTICAL_PROFILE,
)
from planner.swing_parameters import NOMINAL_DZ_M

#: The design's profiles and dy candidates, and its constants (:data:`DESIGN_NAMES`), passed
#: to the kernel as arguments: numba's cache would keep module constants compiled in after
#: they changed (the sole from the MJCF, the swing spline's profile).
DESIGN_NAMES = (
    "backward_dy_cost", "max_sagittal_ratio", "max_step_over_depth_m", "max_step_over_height_m",
    "max_swing_sole_height_m", "sole_back_m", "sole_front_m", "sole_margin_m",
    "step_over_clearance_m", "step_over_margin_m", "vertical_peak", "nominal_dz_m",
)  # fmt: skip


def design_arrays() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(line, vertical, sagittal profiles (P,), dy candidates (C,), constants) of the design."""
    constants = np.array([
        BACKWARD_DY_COST, MAX_SAGITTAL_RATIO, MAX_STEP_OVER_DEPTH_M, MAX_STEP_OVER_HEIGHT_M,
        MAX_SWING_SOLE_HEIGHT_M, SOLE_BACK_M, SOLE_FRONT_M, SOLE_MARGIN_M,
        STEP_OVER_CLEARANCE_M, STEP_OVER_MARGIN_M, VERTICAL_PEAK, NOMINAL_DZ_M,
    ])  # fmt: skip
    return (
        np.ascontiguousarray(LINE_PROFILE, dtype=float),
        np.ascontiguousarray(VERTICAL_PROFILE, dtype=float),
        np.ascontiguousarray(SAGITTAL_PROFILE, dtype=float),
        np.asarray(DY_CANDIDATES_M, dtype=float),
        constants,
    )


@njit(cache=True, nogil=True)
def _strip(verts, nv, radius, lx, ly, ux, uy, half_width):
    """:func:`planner.astar_swing.strip_interval` of one swing direction (ux, uy)."""
    w = half_width + radius
    lo, hi = math.inf, -math.inf
    du_min, du_max = math.inf, -math.inf
    for i in range(nv):
        vx, vy = verts[i, 0] - lx, verts[i, 1] - ly
        du = ux * vx + uy * vy
        dn = -uy * vx + ux * vy
        du_min, du_max = min(du_min, du), max(du_max, du)
        if abs(dn) <= w:
            lo, hi = min(lo, du), max(hi, du)
    n_edges = nv if nv > 2 else nv - 1
    for i in range(n_edges):
        j = (i + 1) % nv
        vxi, vyi = verts[i, 0] - lx, verts[i, 1] - ly
        vxj, vyj = verts[j, 0] - lx, verts[j, 1] - ly
        du_i, du_j = ux * vxi + uy * vyi, ux * vxj + uy * vyj
        dn_i, dn_j = -uy * vxi + ux * vyi, -uy * vxj + ux * vyj
        den = dn_j - dn_i
        if not abs(den) > 1e-12:
            continue
        for border in (-w, w):
            t = (border - dn_i) / den
            if t >= 0.0 and t <= 1.0:
                v = du_i + t * (du_j - du_i)
                lo, hi = min(lo, v), max(hi, v)
    if lo > hi:  # the strip misses the footprint: its whole projection
        lo, hi = du_min, du_max
    return lo - radius, hi + radius


@njit(cache=True, nogil=True)
def raised_swings(lx, ly, ex, ey, hits, shapes, elongated_ratio, strip_half_width, cos_max,
                  design):  # fmt: skip
    """(ok, dz [m], dy [m]) (k,) of the raised swings from (lx, ly) by (ex, ey) (k,) over the
    obstacles ``hits`` (k, m) bool (:func:`planner.astar_swing.raise_swings`): a footprint
    at least ``elongated_ratio`` long is crossed within the angle whose cosine is
    ``cos_max`` of its crossing normal; the strip along the swing is ``strip_half_width``
    [m] to each side; ``design`` is :func:`design_arrays`."""
    line, vertical, sagittal, dys, cst = design
    backward_dy_cost, max_sagittal_ratio, max_depth, max_height = cst[0], cst[1], cst[2], cst[3]
    max_swing_sole, sole_back, sole_front, sole_margin = cst[4], cst[5], cst[6], cst[7]
    clearance, margin, vertical_peak, nominal_dz = cst[8], cst[9], cst[10], cst[11]
    k, m = hits.shape
    ok = np.zeros(k, dtype=np.bool_)
    dz_out = np.full(k, nominal_dz)
    dy_out = np.zeros(k)
    start, end = np.empty(m), np.empty(m)
    n_dy, n_p = dys.shape[0], line.shape[0]
    for r in range(k):
        length = math.hypot(ex[r], ey[r])
        ux = ex[r] / max(length, 1e-9)
        uy = ey[r] / max(length, 1e-9)
        any_hit, bad, square_on = False, False, True
        for j in range(m):
            if not hits[r, j]:
                continue
            any_hit = True
            start[j], end[j] = _strip(shapes.verts[j], shapes.n_verts[j], shapes.radius[j], lx,
                                      ly, ux, uy, strip_half_width)  # fmt: skip
            top = shapes.z[j, 1]
            if top > max_height or end[j] - start[j] > max_depth:
                bad = True
            if shapes.elongation[j] >= elongated_ratio:
                nx, ny = shapes.crossing[j, 0], shapes.crossing[j, 1]
                if not abs(ux * nx + uy * ny) >= cos_max:
                    square_on = False
        best_score, best_dz, best_dy = math.inf, math.inf, dys[0]
        for c in range(n_dy):
            dy_c = dys[c]
            dz_c = nominal_dz
            for j in range(m):
                if not hits[r, j]:
                    continue
                vert = math.inf
                for p in range(n_p):
                    s = line[p] * length + sagittal[p] * dy_c
                    if s + sole_front + sole_margin > start[j] and (
                        s - sole_back - sole_margin < end[j]
                    ):
                        vert = min(vert, vertical[p])
                if math.isfinite(vert):
                    top = shapes.z[j, 1]
                    need = max((top + margin) / max(vert, 1e-12), top + clearance)
                    if vert <= 1e-6:
                        need = math.inf
                    dz_c = max(dz_c, need)
            allowed = abs(dy_c) <= max_sagittal_ratio * length + 1e-12
            if not (dz_c * vertical_peak <= max_swing_sole and allowed):
                dz_c = math.inf
            score = dz_c + backward_dy_cost * max(-dy_c, 0.0)
            if score < best_score:  # np.argmin: the first of the smallest
                best_score, best_dz, best_dy = score, dz_c, dy_c
        if math.isfinite(best_dz) and not bad and any_hit:  # the design's ok
            dz_out[r], dy_out[r] = best_dz, best_dy
            ok[r] = length > 1e-6 and square_on
    return ok, dz_out, dy_out


__all__ = ["DESIGN_NAMES", "design_arrays", "raised_swings"]
