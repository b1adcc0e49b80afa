"""Each cluster as a `scenes.Obstacle` that contains all of its points (methods note 5).

Shape choice: the eigenvalues l1 >= l2 >= l3 of the cluster's covariance (PCA) say which
shapes are candidates, and the smallest candidate volume wins:

- a yawed box (yaw about world z, the minimum-area rectangle around the points' footprint,
  by rotating calipers over the edges of its convex hull) and a vertical cylinder are
  always candidates: a box is natural for boxes, walls and bars, a cylinder for posts;
- a capsule along the principal axis when the cluster is elongated, ``l1 >= elongated_ratio
  l2`` (a log, a tilted pole);
- a sphere when it is compact, ``l1 <= compact_ratio l3`` (a ball).

A large cluster (longer than ``split_min_extent_m`` along its principal axis) is also cut
once at the middle of that axis, each half fitted on its own (no further cut), and the two
halves are kept if their volumes add up to less than ``split_gain`` times the single fit
(an L of two boxes, a post beside a box).

Never an under-approximation: every fit is a bound on the points, not a least-squares
surface: the box spans their extremes, the cylinder's, capsule's and sphere's radius is the
largest distance of any point; then ``inflation_m`` (4 mm: three sigmas of the noise left at
2 m after the smoothing, 7.6 mm / 5, and about the inward pull of a voxel centroid at an
edge) is added on every side for the true surface between and behind the points. Every
point is inside to 1e-9 m by construction (tested). The inflation is small because it
costs most on thin bodies: each mm adds 4 % to a 5 cm bar's volume.

The unseen side: a camera sees only the near faces of an object. What is done about it:

- Standing bodies reach the floor. A cluster whose lowest point is within ``floor_gap_m``
  of the floor (the floor RANSAC removes the lowest few cm) stands on it: the corners of
  its footprint's convex hull are added at floor height (plus the inflation) before the
  box, cylinder and capsule fits, so they cover the column under the visible points down
  to the floor.
- Round bodies are completed: the cylinder's, sphere's and capsule's centre comes from an
  algebraic least-squares circle or sphere fit (Kasa) to the visible arc (the vertices of
  the cluster's convex hull, which lie on it), which puts it where the unseen back side
  closes the arc; only if that fit is ill-conditioned (its
  bounding radius above ``1.25`` times that of an approximate minimum enclosing ball) the
  enclosing ball's centre is used instead. A sphere is not extended to the floor (its fit
  already closes it).
- A box's depth behind a face seen only from the front is not invented: seen from one
  side a tall box gives a slab as deep as its top face's visible part (a head camera above
  a low box sees its top, so a low box comes out nearly whole). The map
  (:mod:`perception.obstacle_map`) merges later views' points into the same object, which
  grows its volume to what has been seen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from perception.cloud_filters import check_points
from perception.containment import volume_m3
from perception.exceptions import PerceptionError
from perception.linalg3 import dot3
from scenes.model import Obstacle

#: Fewest points a cluster needs to be fitted.
MIN_FIT_POINTS = 4
# The least-squares centre is used while its bounding radius is within this factor of the
# approximate minimum enclosing ball's.
_LSQ_RADIUS_FACTOR = 1.25
# Iterations of the Badoiu-Clarkson approximate minimum enclosing ball.
_BALL_ITERATIONS = 60
# Above this many points the ball is run on their convex hull's vertices.
_HULL_FIRST_POINTS = 500


@dataclass(frozen=True)
class FitParams:
    """Parameters of the volume fit.

    Attributes:
        inflation_m: Added on every side of every fitted volume [m], > 0.
        floor_gap_m: A cluster whose lowest point is at most this far above the floor stands
            on it and is extended down to it [m].
        elongated_ratio: l1 / l2 from which a capsule is a candidate.
        compact_ratio: l1 / l3 up to which a sphere is a candidate.
        split_min_extent_m: Clusters longer than this along the principal axis are tried
            cut in two [m].
        split_gain: The cut is kept when the halves' volumes add up to less than this
            fraction of the single fit's.
    """

    inflation_m: float = 0.004
    floor_gap_m: float = 0.10
    elongated_ratio: float = 4.0
    compact_ratio: float = 6.0
    split_min_extent_m: float = 0.5
    split_gain: float = 0.8

    def __post_init__(self) -> None:
        if not self.inflation_m > 0.0:
            raise PerceptionError(
                f"FitParams.inflation_m must be > 0 m (a flat slab of points needs a "
                f"thickness), got {self.inflation_m!r}"
            )
        for name in ("floor_gap_m", "split_min_extent_m"):
            if not getattr(self, name) >= 0.0:
                raise PerceptionError(f"FitParams.{name} must be >= 0 m, got "
                                      f"{getattr(self, name)!r}")
        for name in ("elongated_ratio", "compact_ratio"):
            if not getattr(self, name) >= 1.0:
                raise PerceptionError(f"FitParams.{name} is an eigenvalue ratio >= 1, got "
                                      f"{getattr(self, name)!r}")
        if not 0.0 < self.split_gain <= 1.0:
            raise PerceptionError(f"FitParams.split_gain must be in (0, 1], got "
                                  f"{self.split_gain!r}")


def principal_axes(points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of the points' covariance, largest first [m^2], and the unit axes as
    columns. # (3,), (3, 3)"""
    centred = points_m - points_m.mean(axis=0)
    covariance = np.einsum("ni,nj->ij", centred, centred) / len(points_m)
    values, vectors = np.linalg.eigh(covariance)
    return np.maximum(values[::-1], 0.0), vectors[:, ::-1]


def _extreme_points(points: np.ndarray) -> np.ndarray:
    """The vertices of the points' convex hull (2D: in counter-clockwise order). Every
    fitted volume is convex, so it contains all the points once it contains these; the
    farthest point from any centre is among them. Qhull's joggle ("QJ") handles flat and
    collinear sets (a face seen head-on); it moves the input by about 1e-11 of its extent,
    far below the inflation that the fits add beyond these vertices."""
    if len(points) <= points.shape[1] + 1:
        return points
    try:
        return points[ConvexHull(points, qhull_options="QJ").vertices]
    except (QhullError, ValueError):
        return points


def _enclosing_ball(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Badoiu-Clarkson: step towards the farthest point; a centre within a few % of the
    minimum enclosing ball's, with the exact bounding radius about it. Run on the hull's
    vertices, which hold every farthest point, when there are many points."""
    extreme = _extreme_points(points) if len(points) > _HULL_FIRST_POINTS else points
    centre = 0.5 * (extreme.min(axis=0) + extreme.max(axis=0))
    for k in range(1, _BALL_ITERATIONS + 1):
        offsets = extreme - centre
        far = extreme[np.argmax(np.einsum("ij,ij->i", offsets, offsets))]
        centre = centre + (far - centre) / (k + 1)
    return centre, float(np.linalg.norm(extreme - centre, axis=1).max())


def round_centre(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and bounding radius of a circle (2D points) or sphere (3D points): the
    least-squares (Kasa) fit's centre, which completes an arc seen from one side, unless
    its bounding radius exceeds 1.25 times the enclosing ball's (an ill-conditioned,
    flat set), then the enclosing ball's."""
    ball_centre, ball_radius = _enclosing_ball(points)
    offset = points.mean(axis=0)
    local = points - offset
    design = np.column_stack([2.0 * local, np.ones(len(local))])
    solution, *_ = np.linalg.lstsq(design, np.einsum("ij,ij->i", local, local), rcond=None)
    centre = solution[:-1] + offset
    radius = float(np.linalg.norm(points - centre, axis=1).max())
    if np.all(np.isfinite(centre)) and radius <= _LSQ_RADIUS_FACTOR * ball_radius:
        return centre, radius
    return ball_centre, ball_radius


def _footprint_hull(xy: np.ndarray) -> np.ndarray:
    """Corners of the 2D convex hull in order, or all points when they are (nearly)
    collinear."""
    return _extreme_points(xy)


def _min_area_yaw(hull_xy: np.ndarray) -> float:
    """The yaw of the minimum-area rectangle around a convex polygon (rotating calipers:
    one of its sides lies along an edge of the hull). Among rectangles within 2 % of the
    least area, the one with the most hull perimeter along its sides wins: an L of two
    faces seen from two sides has a hull that is a right triangle, whose rectangle along
    the hypotenuse has the same area as the one along the legs (the box's own). [rad] in
    [0, pi/2)"""
    edges = np.roll(hull_xy, -1, axis=0) - hull_xy
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    edge_angles = np.mod(np.arctan2(edges[:, 1], edges[:, 0]), 0.5 * np.pi)
    angles = np.unique(np.append(edge_angles, 0.0))
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    u = c * hull_xy[:, 0] + s * hull_xy[:, 1]
    v = -s * hull_xy[:, 0] + c * hull_xy[:, 1]
    area = np.ptp(u, axis=1) * np.ptp(v, axis=1)
    near_best = area <= 1.02 * area.min()
    gap = np.abs(np.mod(edge_angles[None, :] - angles[:, None] + 0.25 * np.pi, 0.5 * np.pi)
                 - 0.25 * np.pi)
    aligned = np.where(gap < np.radians(1.0), lengths[None, :], 0.0).sum(axis=1)
    return float(angles[np.argmax(np.where(near_best, aligned, -1.0))])


def fit_box(points_m: np.ndarray, name: str, inflation_m: float) -> Obstacle:
    """The box with yaw about world z around the points: minimum-area footprint, z from
    the lowest to the highest point, ``inflation_m`` added on every side."""
    points = check_points(points_m)
    yaw = _min_area_yaw(_footprint_hull(points[:, :2]))
    c, s = math.cos(yaw), math.sin(yaw)
    u = c * points[:, 0] + s * points[:, 1]
    v = -s * points[:, 0] + c * points[:, 1]
    lo = np.array([u.min(), v.min(), points[:, 2].min()]) - inflation_m
    hi = np.array([u.max(), v.max(), points[:, 2].max()]) + inflation_m
    mid = 0.5 * (lo + hi)
    pos = (c * mid[0] - s * mid[1], s * mid[0] + c * mid[1], mid[2])
    return Obstacle(name=name, shape="box", pos=pos, yaw=yaw, size=tuple(hi - lo))


def fit_vertical_cylinder(points_m: np.ndarray, name: str, inflation_m: float) -> Obstacle:
    """The vertical cylinder around the points: centre by :func:`round_centre` of the
    footprint, z from the lowest to the highest point, ``inflation_m`` on every side."""
    points = check_points(points_m)
    centre, radius = round_centre(points[:, :2])
    z_lo, z_hi = points[:, 2].min() - inflation_m, points[:, 2].max() + inflation_m
    return Obstacle(
        name=name, shape="cylinder", pos=(centre[0], centre[1], 0.5 * (z_lo + z_hi)),
        radius=radius + inflation_m, length=z_hi - z_lo,
    )


def fit_sphere(points_m: np.ndarray, name: str, inflation_m: float) -> Obstacle:
    """The sphere around the points, centre by :func:`round_centre`, plus ``inflation_m``."""
    points = check_points(points_m)
    centre, radius = round_centre(points)
    return Obstacle(name=name, shape="sphere", pos=tuple(centre), radius=radius + inflation_m)


def fit_capsule(points_m: np.ndarray, name: str, inflation_m: float) -> Obstacle:
    """The capsule along the points' principal axis: the axis line through the
    :func:`round_centre` of the points' cross-section, the radius their largest distance
    from it plus ``inflation_m``, the cap centres as close as containment allows."""
    points = check_points(points_m)
    _, axes = principal_axes(points)
    axis, side_a, side_b = axes[:, 0], axes[:, 1], axes[:, 2]
    if axis[2] < 0.0 or (axis[2] == 0.0 and axis[0] < 0.0):
        axis = -axis
    section, _ = round_centre(np.column_stack([dot3(points, side_a), dot3(points, side_b)]))
    base = section[0] * side_a + section[1] * side_b
    t = dot3(points, axis)
    radial = np.linalg.norm(points - base - np.outer(t, axis), axis=1)
    radius = radial.max() + inflation_m
    reach = np.sqrt(np.maximum(radius * radius - radial * radial, 0.0))
    # A point is within the radius of the segment [a, b] on the axis iff a <= t + reach and
    # b >= t - reach: the shortest such segment runs from min(t + reach) to max(t - reach).
    a, b = np.min(t + reach), np.max(t - reach)
    if b - a < 1e-6:  # any centre in [b, a] holds every point: a sphere-like capsule
        a, b = 0.5 * (a + b) - 5e-7, 0.5 * (a + b) + 5e-7
    mid = base + 0.5 * (a + b) * axis
    return Obstacle(
        name=name, shape="capsule", pos=tuple(mid), radius=radius, length=b - a,
        axis=tuple(axis),
    )


def _stands(points: np.ndarray, floor_z_m: float | None, params: FitParams) -> bool:
    """Whether a cluster stands on the floor: its lowest point at most ``floor_gap_m``
    above it."""
    return floor_z_m is not None and points[:, 2].min() <= floor_z_m + params.floor_gap_m


def _with_floor_shadow(points: np.ndarray, floor_z_m: float, params: FitParams) -> np.ndarray:
    """The points plus their footprint hull's corners at floor height. The corners sit
    ``inflation_m`` above the floor, so that the inflated volume ends at the floor (unless
    points lie lower)."""
    corners = _footprint_hull(points[:, :2])
    shadow_z = min(float(floor_z_m) + params.inflation_m, points[:, 2].min())
    shadow = np.column_stack([corners, np.full(len(corners), shadow_z)])
    return np.vstack([points, shadow])


def candidate_shapes(points_m: np.ndarray, params: FitParams = FitParams()) -> tuple[str, ...]:
    """The shapes the PCA eigenvalue ratios allow for a cluster (see the module's text)."""
    values, _ = principal_axes(check_points(points_m))
    shapes = ["box", "cylinder"]
    if values[0] >= params.elongated_ratio * values[1]:
        shapes.append("capsule")
    if values[0] <= params.compact_ratio * values[2]:
        shapes.append("sphere")
    return tuple(shapes)


def _fit_single(points: np.ndarray, name: str, floor_z_m: float | None, params: FitParams):
    """The smallest of the candidate volumes around one cluster's points; ``floor_z_m`` None
    when it does not stand on the floor. The shapes are chosen on all points (PCA); the
    bounds are fitted to the hull's vertices, which decide containment."""
    shapes = candidate_shapes(points, params)
    extreme = _extreme_points(points)
    standing = extreme if floor_z_m is None else _with_floor_shadow(extreme, floor_z_m, params)
    fitters = {"box": fit_box, "cylinder": fit_vertical_cylinder, "capsule": fit_capsule}
    fits = [fitters[shape](standing, name, params.inflation_m)
            for shape in shapes if shape != "sphere"]
    if "sphere" in shapes:
        fits.append(fit_sphere(extreme, name, params.inflation_m))
    return min(fits, key=volume_m3)


def fit_cluster(
    points_m: np.ndarray,
    name: str,
    floor_z_m: float | None = None,
    params: FitParams = FitParams(),
) -> list[Obstacle]:
    """One cluster's volume (or two, when the cut in the middle pays), containing every
    point. ``floor_z_m`` is the floor's height under the cluster [m], None when unknown
    (then nothing is extended to the floor). Names are ``name``, or ``name_a``/``name_b``."""
    points = check_points(points_m, "cluster points")
    if len(points) < MIN_FIT_POINTS:
        raise PerceptionError(
            f"cluster {name!r} has {len(points)} points; a fit needs at least {MIN_FIT_POINTS} "
            "(raise the clustering's min_points)"
        )
    # Whether it stands is the whole cluster's property: each half of a cut inherits it.
    floor_z_m = floor_z_m if _stands(points, floor_z_m, params) else None
    single = _fit_single(points, name, floor_z_m, params)
    _, axes = principal_axes(points)
    t = dot3(points, axes[:, 0])
    if np.ptp(t) <= params.split_min_extent_m:
        return [single]
    half = t < 0.5 * (t.min() + t.max())
    if min(half.sum(), (~half).sum()) < MIN_FIT_POINTS:
        return [single]
    parts = [_fit_single(points[side], f"{name}_{tag}", floor_z_m, params)
             for side, tag in ((half, "a"), (~half, "b"))]
    if sum(volume_m3(p) for p in parts) < params.split_gain * volume_m3(single):
        return parts
    return [single]


def fit_clusters(
    clusters: list[np.ndarray],
    floor_z_m: float | None = None,
    params: FitParams = FitParams(),
    prefix: str = "seen",
) -> list[Obstacle]:
    """The volumes of all clusters, named ``{prefix}{i}`` (and ``_a``/``_b`` when cut)."""
    out: list[Obstacle] = []
    for i, cluster in enumerate(clusters):
        out.extend(fit_cluster(cluster, f"{prefix}{i}", floor_z_m, params))
    return out
