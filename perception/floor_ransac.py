"""The floor (and optionally further planes) by RANSAC, and removing their points.

RANSAC (Fischler and Bolles 1981): draw three points, take the plane through them, count
the points within ``threshold_m`` of it (about 4 cm, methods note 5), keep the plane with
the most. Here all hypotheses are drawn at once from the caller's `numpy.random.Generator`
(the same generator state gives the same plane) and scored on a fixed random subset of the
points; the best one is then refined by a least-squares fit (SVD) to all its inliers and
the inliers are counted again.

The floor has a prior: its normal is within ``max_tilt_rad`` of world +z (the cloud is in
the world frame, by the camera pose from the robot's kinematics; the prior allows for that
pose's error), and optionally its height at x = y = 0 lies in ``height_range_m``. A box's
top face is horizontal too; it only wins if it has more points than the visible floor.

What the threshold costs: points within ``threshold_m`` of the floor go with it, so an
obstacle lower than that vanishes and every other one loses its lowest few cm, which
:mod:`perception.volume_fit` gives back by extending standing bodies down to the floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.cloud_filters import check_points
from perception.exceptions import PerceptionError
from perception.linalg3 import dot3

#: Inlier distance of the floor plane [m] (methods note 5: about 4 cm).
FLOOR_THRESHOLD_M = 0.04
#: Largest angle between the floor's normal and world +z [rad] (10 degrees).
FLOOR_MAX_TILT_RAD = np.radians(10.0)
#: Hypotheses drawn.
RANSAC_ITERATIONS = 200
#: Points the hypotheses are scored on (a random subset; the winner is refit on all).
RANSAC_SCORE_POINTS = 2000


@dataclass(frozen=True)
class Plane:
    """The plane ``normal . p + offset = 0``.

    Attributes:
        normal: Unit normal (3,), world; for the floor it points up (z > 0).
        offset_m: Offset [m]; the floor's height at x = y = 0 is ``-offset_m / normal[2]``.
    """

    normal: np.ndarray
    offset_m: float

    def signed_distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Distance of each point from the plane, positive on the normal's side. # (N,)"""
        return dot3(points_m, self.normal) + self.offset_m

    def height_m(self, x_m, y_m) -> np.ndarray:
        """The plane's z at (x, y), for a plane that is not vertical."""
        n = self.normal
        return -(self.offset_m + n[0] * np.asarray(x_m) + n[1] * np.asarray(y_m)) / n[2]


def _hypotheses(sample: np.ndarray, rng: np.random.Generator, iterations: int):
    """Unit normals and offsets of planes through random triples, (k, 3) and (k,)."""
    triples = sample[rng.integers(0, len(sample), size=(iterations, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    good = norms > 1e-12
    normals = normals[good] / norms[good, None]
    normals *= np.where(normals[:, 2] < 0.0, -1.0, 1.0)[:, None]
    offsets = -np.einsum("ij,ij->i", normals, triples[good, 0])
    return normals, offsets


def _refit(points: np.ndarray, inliers: np.ndarray, normal: np.ndarray) -> Plane:
    """Least-squares plane through the inliers, its normal on the side of ``normal``."""
    chosen = points[inliers]
    centroid = chosen.mean(axis=0)
    _, _, vt = np.linalg.svd(chosen - centroid, full_matrices=False)
    fitted = vt[-1] if vt[-1] @ normal >= 0.0 else -vt[-1]
    return Plane(normal=fitted, offset_m=float(-fitted @ centroid))


def fit_plane_ransac(
    points_m: np.ndarray,
    rng: np.random.Generator,
    threshold_m: float = FLOOR_THRESHOLD_M,
    up=(0.0, 0.0, 1.0),
    max_tilt_rad: float | None = FLOOR_MAX_TILT_RAD,
    height_range_m: tuple[float, float] | None = None,
    iterations: int = RANSAC_ITERATIONS,
) -> tuple[Plane | None, np.ndarray]:
    """The plane with the most points within ``threshold_m``, and its inlier mask (N,).

    ``max_tilt_rad`` None drops the normal prior (any plane, e.g. a wall); with a prior
    the normal is within that angle of ``up``. ``height_range_m`` (low, high) keeps only
    planes whose height at x = y = 0 lies in it. Returns (None, all False) when fewer than
    three points are given or no hypothesis passes the priors.
    """
    points = check_points(points_m)
    if not isinstance(rng, np.random.Generator):
        raise PerceptionError("rng must be a numpy.random.Generator (np.random.default_rng(seed))")
    if not threshold_m > 0.0 or iterations < 1:
        raise PerceptionError(
            f"need threshold_m > 0 m and iterations >= 1, got {threshold_m!r}, {iterations!r}"
        )
    none = np.zeros(len(points), dtype=bool)
    if len(points) < 3:
        return None, none
    score_set = points[rng.permutation(len(points))[:RANSAC_SCORE_POINTS]]
    normals, offsets = _hypotheses(points, rng, iterations)
    keep = np.ones(len(normals), dtype=bool)
    up = np.asarray(up, dtype=float) / np.linalg.norm(up)
    if max_tilt_rad is not None:
        keep &= np.abs(normals @ up) >= np.cos(max_tilt_rad)
    if height_range_m is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            height = -offsets / normals[:, 2]
        keep &= (height >= height_range_m[0]) & (height <= height_range_m[1])
    if not keep.any():
        return None, none
    normals, offsets = normals[keep], offsets[keep]
    distances = np.einsum("ij,kj->ik", score_set, normals) + offsets
    scores = (np.abs(distances) < threshold_m).sum(axis=0)
    best = int(np.argmax(scores))
    inliers = np.abs(dot3(points, normals[best]) + offsets[best]) < threshold_m
    plane = _refit(points, inliers, normals[best] if max_tilt_rad is None else up)
    return plane, np.abs(plane.signed_distance_m(points)) < threshold_m


def remove_planes(
    points_m: np.ndarray,
    rng: np.random.Generator,
    threshold_m: float = FLOOR_THRESHOLD_M,
    extra_planes: int = 0,
    extra_min_points: int = 5000,
    height_range_m: tuple[float, float] | None = None,
) -> tuple[np.ndarray, Plane | None, list[Plane]]:
    """The points off the floor and off up to ``extra_planes`` further planes.

    The floor is fitted with the vertical-normal prior; then, while ``extra_planes`` lasts,
    the largest remaining plane of any orientation (a wall) is removed if it holds at least
    ``extra_min_points`` points. The default removes the floor only: an obstacle's face is a
    plane too, and at 1 cm voxels a 0.5 x 0.5 m face is 2500 points.

    Returns (points left (M, 3), the floor or None, the further planes removed).
    """
    points = check_points(points_m)
    floor, inliers = fit_plane_ransac(
        points, rng, threshold_m=threshold_m, height_range_m=height_range_m
    )
    left = points[~inliers]
    extra: list[Plane] = []
    for _ in range(extra_planes):
        plane, inliers = fit_plane_ransac(left, rng, threshold_m=threshold_m, max_tilt_rad=None)
        if plane is None or inliers.sum() < extra_min_points:
            break
        extra.append(plane)
        left = left[~inliers]
    return left, floor, extra
