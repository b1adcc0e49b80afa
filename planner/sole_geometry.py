"""Obstacle shapes and sole rectangles in the floor plane: exact, vectorised distances.

Each obstacle becomes a horizontal *shape* (:class:`ObstacleShape`): a convex polygon (1
vertex: a point, 2: a segment) swept by a radius, plus its z-extent. A sole (the rectangle
from :data:`~planner.step_over.SOLE_BACK_M` behind to :data:`~planner.step_over.SOLE_FRONT_M`
ahead of the sole frame, :data:`~planner.step_over.SOLE_WIDTH_M` wide) is tested against a
shape by an exact rectangle-polygon distance (separating axes, then vertex-edge distances),
and two soles against each other by :func:`soles_apart`. Used by
:class:`planner.foothold_validity.ObstacleMap` and the A* planner. Positions world [m],
yaws [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.step_over import SOLE_BACK_M, SOLE_FRONT_M, SOLE_WIDTH_M
from scenes import Obstacle
from scenes import footprint as fp

SOLE_HALF_LENGTH_M = 0.5 * (SOLE_BACK_M + SOLE_FRONT_M)
SOLE_HALF_WIDTH_M = 0.5 * SOLE_WIDTH_M
SOLE_CENTRE_FORWARD_M = 0.5 * (SOLE_FRONT_M - SOLE_BACK_M)  # sole centre ahead of its frame
SOLE_CIRCUMRADIUS_M = math.hypot(SOLE_HALF_LENGTH_M, SOLE_HALF_WIDTH_M)
_CORNER_SIGNS = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
_CIRCLE_SEGMENTS = 64


@dataclass(frozen=True)
class ObstacleShape:
    """An obstacle's footprint as a convex polygon swept by a radius, and its heights.

    Attributes:
        name: The obstacle's name.
        vertices: Counter-clockwise polygon (k, 2) in [m], world; k = 1 a point, 2 a segment.
        radius: Sweep radius in [m], >= 0.
        z_low: Lowest z of the obstacle in [m].
        z_high: Highest z of the obstacle in [m].
        bbox: (x_min, y_min, x_max, y_max) of the swept polygon in [m].
        normals: Unit edge normals (m, 2) of the polygon (empty for a point).
        extent: (min, max) of the polygon along each normal, (m, 2) in [m].
        crossing_normal: Unit (2,) direction of the shortest way across the swept polygon
            (the normal of its narrowest pair of supporting lines; (1, 0) for a point).
        elongation: The swept polygon's length across ``crossing_normal`` over its width
            along it (1 for a point or a disc).
    """

    name: str
    vertices: np.ndarray
    radius: float
    z_low: float
    z_high: float
    bbox: tuple[float, float, float, float]
    normals: np.ndarray
    extent: np.ndarray
    crossing_normal: np.ndarray
    elongation: float


def obstacle_shape(obstacle: Obstacle) -> ObstacleShape:
    """The horizontal footprint of ``obstacle`` (see the module docstring)."""
    pos = np.array(obstacle.pos[:2])
    radius = 0.0
    if obstacle.shape == "box":
        vertices = fp.rectangle_corners(pos, obstacle.yaw, *obstacle.size[:2])
    elif obstacle.shape in ("sphere", "capsule"):
        radius = float(obstacle.radius)
        half = 0.0 if obstacle.shape == "sphere" else 0.5 * float(obstacle.length)
        a = obstacle.axis_world()[:2] * half
        vertices = fp.convex_hull_2d(np.array([pos - a, pos + a]))
    elif obstacle.shape == "cylinder":
        axis = obstacle.axis_world()
        if math.hypot(axis[0], axis[1]) < 1e-12:
            vertices, radius = pos[None, :], float(obstacle.radius)
        else:
            u = np.cross(axis, [0.0, 0.0, 1.0])
            u /= np.linalg.norm(u)
            v = np.cross(axis, u)
            theta = np.linspace(0.0, 2.0 * np.pi, _CIRCLE_SEGMENTS, endpoint=False)
            r = float(obstacle.radius) / math.cos(math.pi / _CIRCLE_SEGMENTS)
            ring = r * (np.outer(np.cos(theta), u) + np.outer(np.sin(theta), v))  # (N, 3)
            centre = np.array(obstacle.pos)
            ends = [centre + s * 0.5 * float(obstacle.length) * axis for s in (-1.0, 1.0)]
            vertices = fp.convex_hull_2d(np.vstack([end + ring for end in ends])[:, :2])
    else:
        vertices = fp.convex_hull_2d(obstacle.vertices_world()[:, :2])
    vertices = np.asarray(vertices, dtype=float).reshape(-1, 2)
    low, high = obstacle.z_extent()
    normals = _edge_normals(vertices)
    extent = np.stack([(vertices @ normals.T).min(axis=0), (vertices @ normals.T).max(axis=0)], 1)
    lo_xy, hi_xy = vertices.min(axis=0) - radius, vertices.max(axis=0) + radius
    crossing_normal, elongation = _crossing_axis(vertices, normals, radius)
    return ObstacleShape(
        name=obstacle.name,
        vertices=vertices,
        radius=radius,
        z_low=float(low),
        z_high=float(high),
        bbox=(float(lo_xy[0]), float(lo_xy[1]), float(hi_xy[0]), float(hi_xy[1])),
        normals=normals,
        extent=extent.reshape(-1, 2),
        crossing_normal=crossing_normal,
        elongation=elongation,
    )


def _crossing_axis(
    vertices: np.ndarray, normals: np.ndarray, radius: float
) -> tuple[np.ndarray, float]:
    """(crossing_normal (2,), elongation) of a convex polygon swept by ``radius`` [m]: the
    narrowest of the supporting-line pairs normal to its edges (rotating calipers; the
    minimum width of a convex polygon lies normal to one of its edges)."""
    if len(normals) == 0:
        return np.array([1.0, 0.0]), 1.0
    across = vertices @ normals.T  # (k, m) along each edge normal
    along = vertices @ np.stack([-normals[:, 1], normals[:, 0]], 1).T  # along each edge
    width = np.ptp(across, axis=0) + 2.0 * radius
    length = np.ptp(along, axis=0) + 2.0 * radius
    i = int(np.argmin(width))
    return normals[i].copy(), float(length[i] / max(width[i], 1e-12))


def _edge_normals(vertices: np.ndarray) -> np.ndarray:
    """Unit outward normals of a CCW polygon's edges, (m, 2); one for a segment."""
    k = len(vertices)
    if k < 2:
        return np.zeros((0, 2))
    edges = (np.roll(vertices, -1, axis=0) - vertices) if k > 2 else (vertices[1:] - vertices[:1])
    length = np.hypot(edges[:, 0], edges[:, 1])
    keep = length > 0.0
    edges, length = edges[keep], length[keep]
    return np.stack([edges[:, 1], -edges[:, 0]], axis=1) / length[:, None]


def _point_segments_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances from points ``p`` (..., 2) to segments ``a``-``b`` (..., 2), broadcast."""
    ab = b - a
    denom = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    t = np.minimum(1.0, np.maximum(0.0, np.sum((p - a) * ab, axis=-1) / denom))
    d = p - (a + t[..., None] * ab)
    return np.hypot(d[..., 0], d[..., 1])


def rectangles_shape_distance(
    cx: np.ndarray,
    cy: np.ndarray,
    yaw: np.ndarray,
    half_length: float,
    half_width: float,
    shape: ObstacleShape,
) -> np.ndarray:
    """Distance in [m] from each rectangle to the shape's polygon (radius not subtracted).

    Args:
        cx, cy, yaw: Rectangle centres [m] and headings [rad], each (n,).
        half_length, half_width: Half extents along and across the heading [m].
        shape: The obstacle shape.

    Returns:
        (n,) distances, 0 where rectangle and polygon overlap.
    """
    return rectangles_shape_distance_edges(
        cx, cy, np.cos(yaw), np.sin(yaw), half_length, half_width, shape, shape_edges(shape)
    )


def shape_edges(shape: ObstacleShape) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The shape's polygon edges a -> b (e, 2) and ab = b - a, |ab|^2 (the edge test's
    constants); empty for a point."""
    verts = shape.vertices
    if len(verts) >= 2:
        a = verts if len(verts) > 2 else verts[:1]
        b = np.roll(verts, -1, axis=0) if len(verts) > 2 else verts[1:]
    else:
        a = b = np.zeros((0, 2))
    ab = b - a
    denom = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    return a, b, ab, denom


def _segments_distance_xy(
    px: np.ndarray, py: np.ndarray, edges: tuple[np.ndarray, ...]
) -> np.ndarray:
    """:func:`_point_segments_distance` of points (px, py) (..., 1) to the edges (e,) of
    :func:`shape_edges`, (..., e); the same arithmetic, without the (..., 2) stacks."""
    a, _, ab, denom = edges
    ax, ay, abx, aby = a[:, 0], a[:, 1], ab[:, 0], ab[:, 1]
    dx, dy = px - ax, py - ay
    t = np.minimum(1.0, np.maximum(0.0, (dx * abx + dy * aby) / denom))
    return np.hypot(px - (ax + t * abx), py - (ay + t * aby))


def rectangles_shape_distance_edges(cx, cy, c, s, half_length, half_width, shape, edges):
    """:func:`rectangles_shape_distance` with the headings' cos and sin given."""
    verts = shape.vertices  # (k, 2)
    # Polygon vertices in each rectangle's frame, (n, k, 2).
    dx = verts[None, :, 0] - cx[:, None]
    dy = verts[None, :, 1] - cy[:, None]
    lx = c[:, None] * dx + s[:, None] * dy
    ly = -s[:, None] * dx + c[:, None] * dy
    # Separating axes: the rectangle's own axes ...
    separated = (lx.min(axis=1) >= half_length) | (lx.max(axis=1) <= -half_length)
    separated |= (ly.min(axis=1) >= half_width) | (ly.max(axis=1) <= -half_width)
    # ... and the polygon's edge normals.
    if len(shape.normals):
        n = shape.normals  # (m, 2)
        centre = cx[:, None] * n[None, :, 0] + cy[:, None] * n[None, :, 1]  # (n, m)
        reach = half_length * np.abs(c[:, None] * n[None, :, 0] + s[:, None] * n[None, :, 1])
        reach += half_width * np.abs(-s[:, None] * n[None, :, 0] + c[:, None] * n[None, :, 1])
        gap = np.maximum(
            shape.extent[None, :, 0] - (centre + reach), (centre - reach) - shape.extent[None, :, 1]
        )
        separated |= np.any(gap >= 0.0, axis=1)
    # Distances of disjoint convex polygons: polygon vertices to the rectangle ...
    ox = np.maximum(np.abs(lx) - half_length, 0.0)
    oy = np.maximum(np.abs(ly) - half_width, 0.0)
    dist = np.hypot(ox, oy).min(axis=1)
    # ... and rectangle corners to the polygon's edges.
    if len(verts) >= 2:
        corners_local = _CORNER_SIGNS * (half_length, half_width)  # (4, 2)
        wx = (
            cx[:, None]
            + c[:, None] * corners_local[None, :, 0]
            - s[:, None] * corners_local[None, :, 1]
        )
        wy = (
            cy[:, None]
            + s[:, None] * corners_local[None, :, 0]
            + c[:, None] * corners_local[None, :, 1]
        )
        d = _segments_distance_xy(wx[:, :, None], wy[:, :, None], edges)  # (n, 4, e)
        dist = np.minimum(dist, d.min(axis=(1, 2)))
    return np.where(separated, dist, 0.0)


def points_shape_distance_xy(px, py, shape: ObstacleShape, edges) -> np.ndarray:
    """:func:`points_shape_distance` of points (px, py) (n,), edges from :func:`shape_edges`."""
    verts = shape.vertices
    if len(verts) == 1:
        d = np.hypot(px - verts[0, 0], py - verts[0, 1])
    elif len(verts) == 2:
        d = _segments_distance_xy(px, py, edges)
    else:
        d = _segments_distance_xy(px[:, None], py[:, None], edges).min(axis=1)
        points = np.empty((len(px), 2))
        points[:, 0], points[:, 1] = px, py
        inside = np.all(points @ shape.normals.T <= shape.extent[:, 1][None, :], axis=1)
        d = np.where(inside, 0.0, d)
    return d - shape.radius


def points_shape_distance(points: np.ndarray, shape: ObstacleShape) -> np.ndarray:
    """Distance in [m] from points (n, 2) to the shape (radius subtracted; <= 0 inside)."""
    verts = shape.vertices
    if len(verts) == 1:
        d = np.hypot(points[:, 0] - verts[0, 0], points[:, 1] - verts[0, 1])
    elif len(verts) == 2:
        d = _point_segments_distance(points, verts[0], verts[1])
    else:
        a, b = verts, np.roll(verts, -1, axis=0)
        d = _point_segments_distance(points[:, None, :], a[None], b[None]).min(axis=1)
        inside = np.all(points @ shape.normals.T <= shape.extent[:, 1][None, :], axis=1)
        d = np.where(inside, 0.0, d)
    return d - shape.radius


def soles_apart(
    x: np.ndarray, y: np.ndarray, yaw: np.ndarray, stance: tuple[float, float, float], gap_m: float
) -> np.ndarray:
    """(n,) bool: the soles of sole frames (x, y, yaw) (n,) lie outside the stance sole
    (sole frame ``stance`` = (x, y, yaw)) grown by ``gap_m`` on every side.

    A separating-axis test of two rectangles (the grown one with square corners, so at the
    corners it asks up to 0.41 ``gap_m`` more than the gap): four projections per sole."""
    cx, cy = sole_centres(x, y, yaw)
    return soles_apart_centred(cx, cy, yaw, stance, gap_m)


def soles_apart_centred(
    cx, cy, yaw, stance: tuple[float, float, float], gap_m: float
) -> np.ndarray:
    """:func:`soles_apart` with the soles' centres (cx, cy) given."""
    sx, sy, syaw = stance
    cs, ss = math.cos(syaw), math.sin(syaw)
    # sole centres in the stance sole's centred frame
    scx = sx + SOLE_CENTRE_FORWARD_M * cs
    scy = sy + SOLE_CENTRE_FORWARD_M * ss
    dx, dy = cx - scx, cy - scy
    px = cs * dx + ss * dy
    py = -ss * dx + cs * dy
    rel = yaw - syaw
    cos_rel, sin_rel = np.cos(rel), np.sin(rel)
    c, s = np.abs(cos_rel), np.abs(sin_rel)
    a, b = SOLE_HALF_LENGTH_M, SOLE_HALF_WIDTH_M
    big_a, big_b = a + gap_m, b + gap_m
    apart = np.abs(px) >= big_a + a * c + b * s
    apart |= np.abs(py) >= big_b + a * s + b * c
    pu = cos_rel * px + sin_rel * py  # along the sole's own axes
    pv = -sin_rel * px + cos_rel * py
    apart |= np.abs(pu) >= a + big_a * c + big_b * s
    apart |= np.abs(pv) >= b + big_a * s + big_b * c
    return apart


def sole_centres(x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centres of the sole rectangles of sole frames at (x, y, yaw), world [m]."""
    return (
        x + SOLE_CENTRE_FORWARD_M * np.cos(yaw),
        y + SOLE_CENTRE_FORWARD_M * np.sin(yaw),
    )


def sole_polygon(x: float, y: float, yaw: float) -> np.ndarray:
    """The sole rectangle of a sole frame at (x, y, yaw), CCW corners (4, 2) in [m]."""
    cx, cy = sole_centres(np.array([x]), np.array([y]), np.array([yaw]))
    return fp.rectangle_corners(
        (float(cx[0]), float(cy[0])), yaw, SOLE_BACK_M + SOLE_FRONT_M, SOLE_WIDTH_M
    )


__all__ = [
    "SOLE_CENTRE_FORWARD_M",
    "SOLE_CIRCUMRADIUS_M",
    "SOLE_HALF_LENGTH_M",
    "SOLE_HALF_WIDTH_M",
    "ObstacleShape",
    "obstacle_shape",
    "points_shape_distance",
    "points_shape_distance_xy",
    "rectangles_shape_distance",
    "rectangles_shape_distance_edges",
    "shape_edges",
    "sole_centres",
    "sole_polygon",
    "soles_apart",
    "soles_apart_centred",
]
