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

from perception.cloud_filters import check_points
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
) -> np.ndarray:
    """A cluster label per point, 0 for the largest cluster, 1 for the next, ...; points in
    clusters of fewer than ``min_points`` points get :data:`NOISE`. # (N,) int"""
    points = check_points(points_m)
    if not tolerance_m > 0.0 or min_points < 1:
        raise PerceptionError(
            f"need tolerance_m > 0 m and min_points >= 1, got {tolerance_m!r} and {min_points!r}"
        )
    n = len(points)
    if n == 0:
        return np.zeros(0, dtype=int)
    pairs = cKDTree(points).query_pairs(tolerance_m, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs), dtype=bool), (pairs[:, 0], pairs[:, 1])), (n, n))
    _, components = connected_components(graph, directed=False)
    sizes = np.bincount(components)
    # Rank the components by size, largest first (ties by their first point, stable).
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
