"""Point cloud filters: voxel-grid downsampling and range/box crops.

A 640 x 480 depth image gives up to 307,200 points, most of them on the floor and many
times denser near the camera than far away. The voxel grid (about 1 cm, methods note 5)
keeps one point per occupied cube, the centroid of the points in it, so that the later
stages (RANSAC, clustering, fitting) see an even density and a fixed cost per area; the
centroid also averages some of the depth noise away. All filters are vectorised: integer
voxel keys, one sort (`np.unique`), sums per voxel by `np.bincount`.
"""

from __future__ import annotations

import numpy as np

from perception.exceptions import PerceptionError

#: Edge of a voxel [m] (methods note 5: about 1 cm).
VOXEL_M = 0.01
# Voxel keys are packed into one int64: 21 bits per axis.
_KEY_BITS = 21


def check_points(points_m: np.ndarray, name: str = "points") -> np.ndarray:
    """A point cloud as a float array of shape (N, 3), or an error naming the shape."""
    points = np.asarray(points_m, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise PerceptionError(f"{name} must have shape (N, 3), got {points.shape}")
    return points


def voxel_keys(points_m: np.ndarray, voxel_m: float = VOXEL_M) -> np.ndarray:
    """One int64 per point naming its voxel (equal keys, same cube of edge ``voxel_m``). # (N,)

    The cloud may span at most 2^21 voxels per axis (21 km at 1 cm).
    """
    points = check_points(points_m)
    if not voxel_m > 0.0:
        raise PerceptionError(f"voxel_m must be > 0 m, got {voxel_m!r}")
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    cells = np.floor(points / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    if cells.max() >= 1 << _KEY_BITS:
        raise PerceptionError(
            f"the cloud spans {np.ptp(points, axis=0).max():.4g} m, more than 2^{_KEY_BITS} "
            f"voxels of {voxel_m} m; crop it first or use larger voxels"
        )
    return (cells[:, 0] << (2 * _KEY_BITS)) | (cells[:, 1] << _KEY_BITS) | cells[:, 2]


def voxel_downsample(
    points_m: np.ndarray, voxel_m: float = VOXEL_M, min_points_per_voxel: int = 1
) -> np.ndarray:
    """The centroid of the points in each occupied voxel, in [m]. # (M, 3), M <= N

    Voxels holding fewer than ``min_points_per_voxel`` points are dropped (1 keeps all; 2
    or more also removes isolated outliers where the cloud is dense). The output is in
    the order of the voxel keys, so the same cloud always gives the same output.
    """
    points = check_points(points_m)
    keys = voxel_keys(points, voxel_m)
    if len(keys) == 0:
        return np.zeros((0, 3))
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = np.stack(
        [np.bincount(inverse, weights=points[:, i], minlength=len(counts)) for i in range(3)],
        axis=1,
    )
    centroids = sums / counts[:, None]
    return centroids[counts >= min_points_per_voxel]


def range_mask(
    points_m: np.ndarray, origin_m, min_range_m: float = 0.0, max_range_m: float = np.inf
) -> np.ndarray:
    """Points at a distance from ``origin_m`` in ``[min_range_m, max_range_m]``. # (N,) bool"""
    points = check_points(points_m)
    if not 0.0 <= min_range_m <= max_range_m:
        raise PerceptionError(
            f"need 0 <= min_range_m <= max_range_m, got {min_range_m!r} and {max_range_m!r}"
        )
    distance = np.linalg.norm(points - np.asarray(origin_m, dtype=float), axis=1)
    return (distance >= min_range_m) & (distance <= max_range_m)


def box_mask(points_m: np.ndarray, low_m, high_m) -> np.ndarray:
    """Points inside the axis-aligned box ``low_m <= p <= high_m`` (per axis; use +-inf to
    leave an axis open). # (N,) bool"""
    points = check_points(points_m)
    low = np.broadcast_to(np.asarray(low_m, dtype=float), (3,))
    high = np.broadcast_to(np.asarray(high_m, dtype=float), (3,))
    if np.any(low > high):
        raise PerceptionError(f"box crop: low {low.tolist()} is above high {high.tolist()}")
    return np.all((points >= low) & (points <= high), axis=1)
