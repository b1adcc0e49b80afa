"""2D geometry for horizontal footprints: rectangles, convex hulls, overlap and distance.

All points are in the world's horizontal plane, in [m]. Polygons are convex, given as
``(n, 2)`` arrays of vertices in counter-clockwise order; ``n`` may be 1 (a point) or 2 (a
segment) for degenerate footprints. "Overlap" means a shared region of positive area (or a
point or segment lying strictly inside); shapes that only touch do not overlap.
"""

from __future__ import annotations

import numpy as np

# The robot's standing footprint: a rectangle centred at the point midway between the feet,
# STANCE_LENGTH_M along the heading (yaw) and STANCE_WIDTH_M across it, as a vertical prism
# from the floor up to STANCE_HEIGHT_M.
STANCE_LENGTH_M = 0.30
STANCE_WIDTH_M = 0.40
STANCE_HEIGHT_M = 1.8

# Overlaps smaller than this, in [m], count as touching.
TOLERANCE_M = 1e-9


def rotation_z(yaw: float) -> np.ndarray:
    """Rotation about world z by ``yaw`` in [rad]. # (3, 3)"""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rectangle_corners(
    center_xy: tuple[float, float], yaw: float, length: float, width: float
) -> np.ndarray:
    """Corners of a rectangle, counter-clockwise. # (4, 2)

    Args:
        center_xy: Centre (x, y) in [m].
        yaw: Heading of the ``length`` side in [rad].
        length: Extent along the heading in [m].
        width: Extent across the heading in [m].
    """
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float) * (
        0.5 * length,
        0.5 * width,
    )
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return half @ rot.T + np.asarray(center_xy, dtype=float)


def stance_rectangle(x: float, y: float, yaw: float) -> np.ndarray:
    """The robot's standing footprint at a pose (x [m], y [m], yaw [rad]). # (4, 2)"""
    return rectangle_corners((x, y), yaw, STANCE_LENGTH_M, STANCE_WIDTH_M)


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Convex hull by Andrew's monotone chain, counter-clockwise. # (k, 2), 1 <= k <= n

    Collinear input gives its two end points, a single repeated point gives one point.
    """
    pts = np.unique(np.asarray(points, dtype=float).reshape(-1, 2), axis=0)  # sorted by x, y
    if len(pts) <= 2:
        return pts

    def half_hull(sequence: np.ndarray) -> list[np.ndarray]:
        hull: list[np.ndarray] = []
        for p in sequence:
            while len(hull) >= 2:
                a, b = hull[-2], hull[-1]
                cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
                if cross > 0:
                    break
                hull.pop()
            hull.append(p)
        return hull

    lower = half_hull(pts)
    upper = half_hull(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _edge_normals(polygon: np.ndarray) -> list[np.ndarray]:
    n = len(polygon)
    if n < 2:
        return []
    edges = [polygon[(i + 1) % n] - polygon[i] for i in range(n if n > 2 else 1)]
    normals = []
    for e in edges:
        norm = np.hypot(e[0], e[1])
        if norm > 0.0:
            normals.append(np.array([-e[1], e[0]]) / norm)
    return normals


def convex_polygons_overlap(a: np.ndarray, b: np.ndarray, tol: float = TOLERANCE_M) -> bool:
    """Separating-axis test of two convex polygons (points and segments allowed).

    Returns True when no edge normal of either polygon separates them by more than
    ``-tol`` in [m], i.e. touching polygons do not overlap.
    """
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    normals = _edge_normals(a) + _edge_normals(b)
    if not normals:  # two points
        return bool(np.hypot(*(a[0] - b[0])) < tol)
    for axis in normals:
        pa, pb = a @ axis, b @ axis
        if pa.max() <= pb.min() + tol or pb.max() <= pa.min() + tol:
            return False
    return True


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance in [m] from point ``p`` to the segment ``a``-``b``."""
    p, a, b = (np.asarray(v, dtype=float) for v in (p, a, b))
    ab = b - a
    denom = float(ab @ ab)
    t = 0.0 if denom == 0.0 else float(np.clip((p - a) @ ab / denom, 0.0, 1.0))
    return float(np.hypot(*(p - (a + t * ab))))


def segment_polygon_distance(a: np.ndarray, b: np.ndarray, polygon: np.ndarray) -> float:
    """Distance in [m] from the segment ``a``-``b`` (``a == b``: a point) to a convex polygon.

    Zero when the segment reaches into the polygon. Otherwise the nearest points of two
    disjoint convex polygons are a vertex of one and a point on an edge of the other.
    """
    polygon = np.asarray(polygon, dtype=float).reshape(-1, 2)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if convex_polygons_overlap(np.array([a, b]), polygon, tol=0.0):
        return 0.0
    n = len(polygon)
    edges = [(polygon[i], polygon[(i + 1) % n]) for i in range(n)]
    candidates = [point_segment_distance(p, u, v) for p in (a, b) for u, v in edges]
    candidates += [point_segment_distance(q, a, b) for q in polygon]
    return min(candidates)
