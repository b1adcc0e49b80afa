"""Compiled inner loop of the foothold and swing checks (:mod:`planner.foothold_validity`).

The A* planner asks, for every candidate step, whether its sole lies on free floor and
whether the swept foot meets an obstacle: a few hundred sole rectangles against a few
shapes per expansion. In numpy that is some forty small array operations per call, and
their call overhead, not the arithmetic, was a third of an expansion. Here the same test
runs as one loop per sole and shape, compiled by numba (a wheel, no compiler at install
time). The children's costs (:mod:`planner.astar_cost_kernel`) and the raised swings'
design (:mod:`planner.step_over_kernel`) are compiled the same way; all of them when the
first planner is made (:mod:`planner.kernel_warm_up`).

:func:`sole_collisions` is :meth:`ObstacleMap._collisions`'s test, row by row:

1. a sole whose centre the raster ``near`` (the distance field thresholded at the
   circumradius plus margin plus one cell diagonal) puts far from every candidate is free;
2. a bounding-box test per shape (and the z-overlap of the swept column, when given);
3. the centre's distance to the shape settles most cases (the sole lies within its
   circumcircle and contains the circle of its half-width);
4. else the exact rectangle-polygon distance (separating axes, then vertex-edge
   distances, :func:`planner.sole_geometry.rectangles_shape_distance_edges`).

It returns booleans only, computed with the numpy path's arithmetic in the same order; a
test compares both on random soles (``tests/test_footprint_kernels.py``).

Shapes are packed once per map into padded arrays (:class:`PackedShapes`): ``verts``
(m, K, 2) with ``n_verts`` (m,), ``normals`` and ``extent`` (m, N, 2) with ``n_normals``,
the edges' start ``edge_a``, direction ``edge_ab`` (m, E, 2) and squared length
``edge_denom`` (m, E) with ``n_edges``, ``radius`` (m,), ``bbox`` (m, 4), ``z`` (m, 2), and
the footprints' ``elongation`` (m,) and ``crossing`` normal (m, 2); and ``sole`` (4,), the
sole rectangle (centre ahead of the sole frame, circumradius, half length, half width [m]).
Every constant a kernel uses comes in through its arguments: numba's cache would keep a
module constant (the sole's size from the MJCF, say) compiled in after it changed.
Positions are world [m].
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from planner.sole_geometry import (
    SOLE_CENTRE_FORWARD_M,
    SOLE_CIRCUMRADIUS_M,
    SOLE_HALF_LENGTH_M,
    SOLE_HALF_WIDTH_M,
    ObstacleShape,
)


class PackedShapes(NamedTuple):
    """The shapes of a map in padded arrays (see the module docstring)."""

    verts: np.ndarray
    n_verts: np.ndarray
    normals: np.ndarray
    extent: np.ndarray
    n_normals: np.ndarray
    edge_a: np.ndarray
    edge_ab: np.ndarray
    edge_denom: np.ndarray
    n_edges: np.ndarray
    radius: np.ndarray
    bbox: np.ndarray
    z: np.ndarray
    elongation: np.ndarray
    crossing: np.ndarray
    sole: np.ndarray


def pack_shapes(shapes, edges) -> PackedShapes:
    """Pack ``shapes`` (:class:`ObstacleShape`, m) and their :func:`shape_edges` (m)."""
    m = len(shapes)
    k = max([len(s.vertices) for s in shapes] + [1])
    n = max([len(s.normals) for s in shapes] + [1])
    e = max([len(a) for a, _, _, _ in edges] + [1])
    verts, normals, extent = np.zeros((m, k, 2)), np.zeros((m, n, 2)), np.zeros((m, n, 2))
    edge_a, edge_ab, edge_denom = np.zeros((m, e, 2)), np.zeros((m, e, 2)), np.ones((m, e))
    counts = np.zeros((3, m), dtype=np.int64)
    for j, (shape, (a, _, ab, denom)) in enumerate(zip(shapes, edges, strict=True)):
        shape: ObstacleShape
        counts[:, j] = len(shape.vertices), len(shape.normals), len(a)
        verts[j, : len(shape.vertices)] = shape.vertices
        normals[j, : len(shape.normals)] = shape.normals
        extent[j, : len(shape.normals)] = shape.extent
        edge_a[j, : len(a)], edge_ab[j, : len(a)], edge_denom[j, : len(a)] = a, ab, denom
    return PackedShapes(
        verts, counts[0], normals, extent, counts[1], edge_a, edge_ab, edge_denom, counts[2],
        np.array([s.radius for s in shapes], dtype=float).reshape(m),
        np.array([s.bbox for s in shapes], dtype=float).reshape(m, 4),
        np.array([(s.z_low, s.z_high) for s in shapes], dtype=float).reshape(m, 2),
        np.array([s.elongation for s in shapes], dtype=float).reshape(m),
        np.array([s.crossing_normal for s in shapes], dtype=float).reshape(m, 2),
        np.array([SOLE_CENTRE_FORWARD_M, SOLE_CIRCUMRADIUS_M, SOLE_HALF_LENGTH_M,
                  SOLE_HALF_WIDTH_M]),
    )  # fmt: skip


@njit(cache=True, nogil=True)
def _segment_distance(px, py, ax, ay, abx, aby, denom):
    """Distance from (px, py) to the segment a -> a + ab (``denom`` = |ab|^2, > 0)."""
    t = min(1.0, max(0.0, ((px - ax) * abx + (py - ay) * aby) / denom))
    return math.hypot(px - (ax + t * abx), py - (ay + t * aby))


@njit(cache=True, nogil=True)
def _point_distance(px, py, j, p):
    """:func:`planner.sole_geometry.points_shape_distance_xy` of one point (radius
    subtracted)."""
    verts, nv = p.verts, p.n_verts[j]
    if nv == 1:
        d = math.hypot(px - verts[j, 0, 0], py - verts[j, 0, 1])
    else:
        edge_a, edge_ab, edge_denom = p.edge_a, p.edge_ab, p.edge_denom
        d = math.inf
        for e in range(p.n_edges[j]):
            de = _segment_distance(
                px, py, edge_a[j, e, 0], edge_a[j, e, 1], edge_ab[j, e, 0], edge_ab[j, e, 1],
                edge_denom[j, e],
            )  # fmt: skip
            d = min(d, de)
        if nv > 2:
            normals, extent = p.normals, p.extent
            inside = True
            for i in range(p.n_normals[j]):
                if px * normals[j, i, 0] + py * normals[j, i, 1] > extent[j, i, 1]:
                    inside = False
                    break
            if inside:
                d = 0.0
    return d - p.radius[j]


@njit(cache=True, nogil=True)
def _rectangle_distance(cx, cy, c, s, hl, hw, j, p):
    """:func:`planner.sole_geometry.rectangles_shape_distance_edges` of one rectangle
    (centre (cx, cy), heading cos/sin (c, s), half extents hl, hw) and shape ``j``: 0 where
    they overlap, radius not subtracted."""
    verts, nv = p.verts, p.n_verts[j]
    lx_min, lx_max, ly_min, ly_max = math.inf, -math.inf, math.inf, -math.inf
    dist = math.inf
    for i in range(nv):
        dx, dy = verts[j, i, 0] - cx, verts[j, i, 1] - cy
        lx = c * dx + s * dy
        ly = -s * dx + c * dy
        lx_min, lx_max = min(lx_min, lx), max(lx_max, lx)
        ly_min, ly_max = min(ly_min, ly), max(ly_max, ly)
        ox = max(abs(lx) - hl, 0.0)
        oy = max(abs(ly) - hw, 0.0)
        dist = min(dist, math.hypot(ox, oy))
    separated = lx_min >= hl or lx_max <= -hl or ly_min >= hw or ly_max <= -hw
    if not separated:
        normals, extent = p.normals, p.extent
        for i in range(p.n_normals[j]):
            n0, n1 = normals[j, i, 0], normals[j, i, 1]
            centre = cx * n0 + cy * n1
            reach = hl * abs(c * n0 + s * n1)
            reach += hw * abs(-s * n0 + c * n1)
            gap = max(extent[j, i, 0] - (centre + reach), (centre - reach) - extent[j, i, 1])
            if gap >= 0.0:
                separated = True
                break
    if not separated:
        return 0.0
    if nv >= 2:
        edge_a, edge_ab, edge_denom = p.edge_a, p.edge_ab, p.edge_denom
        for corner in range(4):
            sx = hl if corner == 0 or corner == 3 else -hl
            sy = hw if corner < 2 else -hw
            wx = cx + c * sx - s * sy
            wy = cy + s * sx + c * sy
            for e in range(p.n_edges[j]):
                de = _segment_distance(
                    wx, wy, edge_a[j, e, 0], edge_a[j, e, 1], edge_ab[j, e, 0],
                    edge_ab[j, e, 1], edge_denom[j, e],
                )  # fmt: skip
                dist = min(dist, de)
    return dist


@njit(cache=True, nogil=True)
def _sole_hits(x, y, c, s, margin, z_low, z_high, use_z, tol, candidates, near, raster, p, out):
    """Set ``out[j]`` (m,) where the sole of sole frame (x, y), heading cos/sin (c, s), is
    within ``margin`` of candidate shape j (and the column z_low..z_high meets it, with
    ``use_z``); the raster ``near`` first (see :func:`sole_collisions`). Returns whether
    any was set."""
    forward, circumradius, half_length, half_width = p.sole[0], p.sole[1], p.sole[2], p.sole[3]
    cx = x + forward * c
    cy = y + forward * s
    if near.shape[0] > 0:
        ny = int(raster[4])
        ix = int(math.floor((cx - raster[0]) / raster[2]))
        iy = int(math.floor((cy - raster[1]) / raster[2]))
        if ix < 0 or iy < 0 or ix >= int(raster[3]) or iy >= ny or not near[ix * ny + iy]:
            return False
    reach = circumradius + margin
    bbox, z = p.bbox, p.z
    found = False
    for j in range(candidates.shape[0]):
        if not candidates[j]:
            continue
        if not (cx + reach > bbox[j, 0] and cx - reach < bbox[j, 2]):
            continue
        if not (cy + reach > bbox[j, 1] and cy - reach < bbox[j, 3]):
            continue
        if use_z and not (z[j, 1] > z_low + tol and z[j, 0] < z_high - tol):
            continue
        d_centre = _point_distance(cx, cy, j, p)
        if d_centre < half_width + margin:
            hit = True
        elif d_centre < reach:
            d = _rectangle_distance(cx, cy, c, s, half_length, half_width, j, p)
            hit = d < p.radius[j] + margin
        else:
            hit = False
        if hit:
            out[j] = True
            found = True
    return found


@njit(cache=True, nogil=True)
def sole_collisions(x, y, c, s, margin, z_low, z_high, use_z, tol, candidates, near, raster, p):
    """(n, m) bool: the sole of sole frame (x, y) with heading cos/sin (c, s) (n,) within
    ``margin`` [m] of shape j (among ``candidates`` (m,) bool); with ``use_z`` only where
    the column z_low..z_high (n,) [m] overlaps the shape's z-extent by more than ``tol``.

    ``near`` (flat bool raster) and ``raster`` = (x0, y0, cell, nx, ny): a sole whose
    centre falls on a False cell (or outside the raster) is free; an empty ``near`` tests
    every sole."""
    n, m = x.shape[0], candidates.shape[0]
    out = np.zeros((n, m), dtype=np.bool_)
    for r in range(n):
        zl = z_low[r] if use_z else 0.0
        zh = z_high[r] if use_z else 0.0
        _sole_hits(x[r], y[r], c[r], s[r], margin, zl, zh, use_z, tol, candidates, near, raster,
                   p, out[r])  # fmt: skip
    return out


@njit(cache=True, nogil=True)
def _raster_value(x, y, grid, raster, outside):
    """``grid`` (flat) at the cell of (x, y), ``outside`` beyond the raster."""
    ny = int(raster[4])
    ix = int(math.floor((x - raster[0]) / raster[2]))
    iy = int(math.floor((y - raster[1]) / raster[2]))
    if ix < 0 or iy < 0 or ix >= int(raster[3]) or iy >= ny:
        return outside
    return grid[ix * ny + iy]


@njit(cache=True, nogil=True)
def _apart(cx, cy, yaw, scx, scy, cs, ss, syaw, gap, sole):
    """:func:`planner.sole_geometry.soles_apart_centred` of one sole (centre (cx, cy),
    yaw) and the stance sole (centre (scx, scy), cos/sin (cs, ss) of its yaw ``syaw``);
    ``sole`` as :attr:`PackedShapes.sole`."""
    dx, dy = cx - scx, cy - scy
    px = cs * dx + ss * dy
    py = -ss * dx + cs * dy
    rel = yaw - syaw
    cos_rel, sin_rel = math.cos(rel), math.sin(rel)
    c, s = abs(cos_rel), abs(sin_rel)
    a, b = sole[2], sole[3]
    big_a, big_b = a + gap, b + gap
    if abs(px) >= big_a + a * c + b * s or abs(py) >= big_b + a * s + b * c:
        return True
    pu = cos_rel * px + sin_rel * py
    pv = -sin_rel * px + cos_rel * py
    return abs(pu) >= a + big_a * c + big_b * s or abs(pv) >= b + big_a * s + big_b * c


@njit(cache=True, nogil=True)
def surely_apart(fx, fy, yaw, scx, scy, cs, ss, syaw, gap, sole, offset, slack):
    """Whether :func:`_apart` is surely True for the sole whose centre lies within
    ``offset`` [m] ahead of (fx, fy) along its yaw (0: at it), without its trigonometry: a
    bound of the separating-axis test (``|sin(rel)| <= min(1, |rel|)``, ``cos <= 1``) with
    ``slack`` [m] for the rounding. A sole that this clears is apart; else ask :func:`_apart`."""
    dx, dy = fx - scx, fy - scy
    px = cs * dx + ss * dy
    py = -ss * dx + cs * dy
    r = min(1.0, abs(yaw - syaw))
    a, b = sole[2], sole[3]
    if abs(px) >= (a + gap) + a + b * r + offset + slack:
        return True
    return abs(py) >= (b + gap) + b + a * r + offset * r + slack


@njit(cache=True, nogil=True)
def _nominal_swing(lift, ex, ey, dyaw, line, z_line, stance_sole, checks, every, frames, p,
                   buffers, out):  # fmt: skip
    """:func:`placeable_steps`' nominal swing from ``lift`` (x, y, yaw) by (ex, ey, dyaw):
    whether its soles at ``line`` keep the gap ``checks[1]`` from the stance sole
    (``stance_sole`` = centre x, y, cos, sin, yaw); if so, the shapes that its swept
    columns meet set in ``out`` (m,). ``frames`` = (near raster, frame raster, raster);
    ``buffers`` (6, n) scratch (row 5: whether a sample's cos/sin are known)."""
    lx, ly, lyaw = lift[0], lift[1], lift[2]
    scx, scy, cs, ss, syaw = stance_sole[0], stance_sole[1], stance_sole[2], stance_sole[3], \
        stance_sole[4]  # fmt: skip
    swing_gap, swing_margin, leg_height, tol, slack = checks[1], checks[3], checks[5], \
        checks[6], checks[7]  # fmt: skip
    near_swing, frame_swing, raster = frames
    sole, forward = p.sole, p.sole[0]
    offset = abs(forward)
    sx, sy, c_t, s_t, yaws = buffers[0], buffers[1], buffers[2], buffers[3], buffers[4]
    known = buffers[5]
    n_line = line.shape[0]
    for t in range(n_line):
        sx[t], sy[t], yaw_t = lx + line[t] * ex, ly + line[t] * ey, lyaw + line[t] * dyaw
        yaws[t], known[t] = yaw_t, 0.0
        if surely_apart(sx[t], sy[t], yaw_t, scx, scy, cs, ss, syaw, swing_gap, sole, offset,
                        slack):  # fmt: skip
            continue
        c_t[t], s_t[t], known[t] = math.cos(yaw_t), math.sin(yaw_t), 1.0
        fx = sx[t] + forward * c_t[t]
        fy = sy[t] + forward * s_t[t]
        if not _apart(fx, fy, yaw_t, scx, scy, cs, ss, syaw, swing_gap, sole):
            return False
    use_frames = frame_swing.shape[0] > 0
    for t in range(n_line):
        if use_frames and not _raster_value(sx[t], sy[t], frame_swing, raster, True):
            continue  # the sole's centre is on no near cell: no hit (as _sole_hits says)
        if known[t] == 0.0:
            c_t[t], s_t[t] = math.cos(yaws[t]), math.sin(yaws[t])
        z = z_line[t]
        _sole_hits(sx[t], sy[t], c_t[t], s_t[t], swing_margin, z, z + leg_height, True, tol,
                   every, near_swing, raster, p, out)  # fmt: skip
    return True


@njit(cache=True, nogil=True)
def placeable_steps(stance, cx, cy, cyaw, cos_c, sin_c, lift, line, z_line, checks, maps, p):
    """The candidate steps (k,) from the stance sole frame ``stance`` = (x, y, yaw, cos yaw,
    sin yaw) to the sole frames (cx, cy, cyaw) with cos/sin (cos_c, sin_c) that can be
    placed, and what their nominal swings meet: (indices (q,), hits (q, m) bool).

    A step is placed when, in this order (cheap tests first), the upper body over the
    point between the feet and halfway from there to the stance foot keeps its distance
    (``maps[3]``, the flat distance raster of tall obstacles, at least ``checks[4]``), the
    new sole keeps the gap ``checks[0]`` from the stance sole, it lies on free floor
    (margin ``checks[2]``, the shapes ``maps[0]`` that block a foothold, their raster
    ``maps[1]``), and the nominal swing from the lift-off ``lift`` = (x, y, yaw), sampled
    at ``line`` (n,), keeps the gap ``checks[1]`` from the stance sole. Its swing then
    meets shape j where a sample's swept column (sole height ``z_line`` (n,) up to
    ``checks[5]`` above it, margin ``checks[3]``, the raster ``maps[2]``) overlaps it.
    ``checks[6]`` is the z tolerance; ``maps[4]`` the raster (x0, y0, cell, nx, ny).

    Two fast paths skip the trigonometry of most swing samples and give the same result:
    :func:`surely_apart` (slack ``checks[7]``) before the exact gap to the stance sole, and
    ``maps[5]``, a raster of the sole frames (not centres) that may lie near an obstacle
    (``maps[2]``'s threshold grown by the centre's offset and one more cell diagonal: the
    distance field is 1-Lipschitz), before the swing's collision test; an empty
    ``maps[5]`` tests every sample."""
    x, y, syaw, cs, ss = stance[0], stance[1], stance[2], stance[3], stance[4]
    lx, ly, lyaw = lift[0], lift[1], lift[2]
    foot_gap, sole_margin, need, tol, slack = checks[0], checks[2], checks[4], checks[6], checks[7]
    blocks, near_foot, near_swing, body, raster, frame_swing = maps
    frames = (near_swing, frame_swing, raster)
    every = np.ones(blocks.shape[0], dtype=np.bool_)
    sole, forward = p.sole, p.sole[0]
    scx = x + forward * cs
    scy = y + forward * ss
    k, n_line = cx.shape[0], line.shape[0]
    keep = np.empty(k, dtype=np.int64)
    hits = np.zeros((k, blocks.shape[0]), dtype=np.bool_)
    free = np.zeros(blocks.shape[0], dtype=np.bool_)
    buffers = np.empty((6, n_line))
    stance_sole = np.array([scx, scy, cs, ss, syaw])
    two_pi = 2.0 * math.pi
    q = 0
    for i in range(k):
        mx, my = 0.5 * (x + cx[i]), 0.5 * (y + cy[i])
        if _raster_value(mx, my, body, raster, math.inf) < need:
            continue
        if _raster_value(0.5 * (mx + x), 0.5 * (my + y), body, raster, math.inf) < need:
            continue
        fx = cx[i] + forward * cos_c[i]
        fy = cy[i] + forward * sin_c[i]
        if not (
            surely_apart(fx, fy, cyaw[i], scx, scy, cs, ss, syaw, foot_gap, sole, 0.0, slack)
            or _apart(fx, fy, cyaw[i], scx, scy, cs, ss, syaw, foot_gap, sole)
        ):
            continue
        if _sole_hits(cx[i], cy[i], cos_c[i], sin_c[i], sole_margin, 0.0, 0.0, False, tol,
                      blocks, near_foot, raster, p, free):  # fmt: skip
            free[:] = False
            continue
        ex, ey = cx[i] - lx, cy[i] - ly
        dyaw = (cyaw[i] - lyaw + math.pi) % two_pi - math.pi
        if not _nominal_swing(lift, ex, ey, dyaw, line, z_line, stance_sole, checks, every,
                              frames, p, buffers, hits[q]):  # fmt: skip
            continue
        keep[q] = i
        q += 1
    return keep[:q], hits[:q]


__all__ = ["PackedShapes", "pack_shapes", "placeable_steps", "sole_collisions", "surely_apart"]
