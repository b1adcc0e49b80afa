"""Euclidean clustering: points closer than a tolerance, directly or by a chain, belong to
one object.

The pairs within ``tolerance_m`` come from a k-d tree (`scipy.spatial.cKDTree.query_pairs`)
and the clusters are the connected components of that neighbour graph
(`scipy.sparse.csgraph.connected_components`), which is the region growing of PCL's
`EuclideanClusterExtraction` without a loop over points. The tolerance must be above the
cloud's point spacing (1 cm voxels: about 1.4 cm between diagonal neighbours, more at the
sensor's far range, where noise spreads the points) and below the gap that must separate
two objects (10 cm in the tests).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from perception.cloud_filters import check_points, voxel_keys
from perception.exceptions import PerceptionError

#: Largest distance between neighbouring points of one cluster [m].
CLUSTER_TOLERANCE_M = 0.03
#: Smallest cluster kept [points]; at 1 cm voxels 30 points is a patch of about 5 x 6 cm.
MIN_CLUSTER_POINTS = 30
#: Label of points in no kept cluster.
NOISE = -1


def euclidean_clusters(
    points_m: np.ndarray,
    tolerance_m: float = CLUSTER_TOLERANCE_M,
    min_points: int = MIN_CLUSTER_POINTS,
    coarse_voxel_m: float | None = None,
) -> np.ndarray:
    """A cluster label per point, 0 for the largest cluster, 1 for the next, ...; points in
    clusters of fewer than ``min_points`` points get :data:`NOISE`. # (N,) int

    ``coarse_voxel_m`` (e.g. 0.02 m, below the tolerance) links the centroids of that
    coarser voxel grid instead of the points, and each point takes its voxel's cluster:
    at 2 cm about 16 times fewer neighbour pairs for a 1 cm cloud, and still apart what is
    more than ``tolerance_m`` plus a coarse voxel's diagonal apart (two points in one
    coarse voxel are always one cluster). It approximates the points' clustering where
    the cloud is dense (a 1 cm voxel cloud fills the coarse voxels, their centroids lie
    about 2 cm apart); a sparse chain of points nearly the tolerance apart may break at a
    coarse voxel's boundary. None links the points themselves.
    """
    points = check_points(points_m)
    if not tolerance_m > 0.0 or min_points < 1:
        raise PerceptionError(
            f"need tolerance_m > 0 m and min_points >= 1, got {tolerance_m!r} and {min_points!r}"
        )
    if coarse_voxel_m is not None and not 0.0 < coarse_voxel_m < tolerance_m:
        raise PerceptionError(
            f"coarse_voxel_m must be in (0, tolerance_m = {tolerance_m}) m or None, got "
            f"{coarse_voxel_m!r}"
        )
    if len(points) == 0:
        return np.zeros(0, dtype=int)
    if coarse_voxel_m is None:
        nodes, inverse = points, np.arange(len(points))
    else:
        _, inverse, counts = np.unique(
            voxel_keys(points, coarse_voxel_m), return_inverse=True, return_counts=True
        )
        nodes = np.stack(
            [np.bincount(inverse, weights=points[:, i]) for i in range(3)], axis=1
        ) / counts[:, None]
    n = len(nodes)
    pairs = cKDTree(nodes).query_pairs(tolerance_m, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs), dtype=bool), (pairs[:, 0], pairs[:, 1])), (n, n))
    _, components = connected_components(graph, directed=False)
    components = components[inverse]
    sizes = np.bincount(components)
    # Rank the components by their number of points, largest first (ties stable).
    order = np.argsort(-sizes, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    labels = rank[components]
    labels[sizes[components] < min_points] = NOISE
    return labels


def split_clusters(points_m: np.ndarray, labels: np.ndarray) -> list[np.ndarray]:
    """The points of each cluster, by label 0, 1, ... (noise left out). # list of (n_i, 3)"""
    points = check_points(points_m)
    labels = np.asarray(labels)
    if labels.shape != (len(points),):
        raise PerceptionError(f"labels must have shape ({len(points)},), got {labels.shape}")
    kept = labels >= 0
    if not kept.any():
        return []
    order = np.argsort(labels[kept], kind="stable")
    sorted_labels = labels[kept][order]
    bounds = np.flatnonzero(np.diff(sorted_labels)) + 1
    return np.split(points[kept][order], bounds)
