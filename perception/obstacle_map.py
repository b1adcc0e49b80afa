"""A map of the obstacles seen so far: kept out of view, merged over views, carved free.

The map holds, per remembered object, the world points seen on it (thinned to one point
per voxel) and the volumes fitted to them (:func:`perception.volume_fit.fit_cluster`). Each
:meth:`ObstacleMap.update` with a new depth view and the clusters found in it does three
things, in this order:

1. Free-space carving, per remembered point: a point is *seen free* when it projects into
   the image, its planar depth lies within the camera's range, and the measured depth at
   its pixel, taken as the **minimum over the 3 x 3 pixels** around it (so that a ray
   grazing the object's silhouette gives no evidence), is farther than the point by more
   than ``free_margin_m + free_sigmas sigma(z)`` (sigma = k z^2 of the raw sensor): the
   camera sees the floor, or something else behind it, through the space the point
   occupied. The defaults (2 cm + 1 sigma, 3.1 cm at 2.35 m) are for smoothed images (the
   pipeline's; their noise is sigma / 5, so the margin is over 3 sigmas of the difference of
   two smoothed measurements) and small enough to carve a point 4 cm above the floor seen
   from the head at 2.4 m, where the floor behind it is only about 6 cm farther; for raw
   images raise ``free_sigmas`` to 3. Pixels with
   no measurement give no evidence; a nearer measurement (occlusion) gives none either.
   Points within ``frozen_radius_m`` of the robot (horizontally) are never carved: the
   camera cannot see the space around the feet (methods note 5, about 1.2 m), so what was
   seen there is kept, frozen. Points out of view are kept: an obstacle that left the view
   stays.
2. Association: a new cluster belongs to every remembered object with a point within
   ``association_distance_m`` of one of its own (the clustering's rule, across views); they
   merge into one object, their points united, so a later view of another side grows the
   volume. A cluster near no object starts a new one.
3. Objects left with fewer than ``min_points`` points are dropped (a view showed them free);
   changed objects are refitted. An object whose points all lie within
   ``association_distance_m`` of another's volume is merged into it (what is left of a
   moved object where the view could not carve it, e.g. hidden inside its new place).

Moving obstacles are followed by replacement, not by a velocity estimate: the view carves
the space the object has left and adds the points where it is now. The map's obstacles
therefore have zero velocity; a fast object leaves a trail where the view cannot see
(frozen zone, occlusion) until a later view carves it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import minimum_filter
from scipy.spatial import cKDTree

from perception.cloud_filters import VOXEL_M, check_points, voxel_keys
from perception.clustering import MIN_CLUSTER_POINTS
from perception.containment import outside_distance_m
from perception.depth_cloud import (
    CameraIntrinsics,
    depth_sigma_m,
    pose_matrix,
    valid_depth_mask,
    world_to_pixels,
)
from perception.exceptions import PerceptionError
from perception.volume_fit import FitParams, fit_cluster
from scenes.model import Obstacle


@dataclass(frozen=True)
class MapParams:
    """Parameters of the obstacle map.

    Attributes:
        association_distance_m: A cluster and a remembered object with points this close
            are one object [m].
        free_margin_m: Fixed part of how much farther the measured depth must be for a
            point to be seen free [m].
        free_sigmas: Raw-sensor noise sigmas (k z^2) added to that margin.
        frozen_radius_m: Horizontal distance from the robot within which nothing is carved
            [m].
        min_points: Objects with fewer points are dropped.
        voxel_m: The stored points are thinned to one (the newest) per voxel of this edge
            [m].
        fit: The volume fit's parameters.
    """

    association_distance_m: float = 0.05
    free_margin_m: float = 0.02
    free_sigmas: float = 1.0
    frozen_radius_m: float = 1.2
    min_points: int = MIN_CLUSTER_POINTS
    voxel_m: float = VOXEL_M
    fit: FitParams = field(default_factory=FitParams)


@dataclass(frozen=True)
class DepthView:
    """A depth image with the camera that took it.

    Attributes:
        depth_m: Planar depth (H, W) [m], 0 where there is no measurement.
        intrinsics: The camera.
        world_from_camera: The camera's pose (4x4 or (R, t)), MuJoCo's camera frame.
    """

    depth_m: np.ndarray
    intrinsics: CameraIntrinsics
    world_from_camera: object

    @functools.cached_property
    def nearest_depth_m(self) -> np.ndarray:
        """The nearest valid depth among each pixel's 3 x 3 neighbours, 0 where any of them
        has no measurement (computed once per view). # (H, W) [m]"""
        depth = self.intrinsics.check_image(self.depth_m)
        measured = np.where(valid_depth_mask(depth, self.intrinsics), depth, 0.0)
        return minimum_filter(measured, size=3, mode="constant", cval=0.0)

    def seen_free(
        self, points_world_m: np.ndarray, margin_m: float, sigmas: float
    ) -> np.ndarray:
        """Which points the view sees through (the test in the module's text). # (N,) bool"""
        nearest = self.nearest_depth_m
        u, v, z = world_to_pixels(points_world_m, self.intrinsics, self.world_from_camera)
        cam = self.intrinsics
        col, row = np.round(u), np.round(v)
        visible = (
            (col >= 0) & (col < cam.width_px) & (row >= 0) & (row < cam.height_px)
            & (z >= cam.min_range_m) & (z <= cam.max_range_m)
        )
        free = np.zeros(len(z), dtype=bool)
        at = nearest[row[visible].astype(int), col[visible].astype(int)]
        zv = z[visible]
        free[visible] = (at > 0.0) & (at > zv + margin_m + sigmas * depth_sigma_m(zv))
        return free


@dataclass
class _Entry:
    """One remembered object: its id, its points (M, 3) [m] and its fitted volumes."""

    ident: int
    points_m: np.ndarray
    volumes: list[Obstacle] = field(default_factory=list)


class ObstacleMap:
    """The obstacles seen so far (see the module's text for the rules)."""

    def __init__(self, params: MapParams = MapParams()) -> None:
        self.params = params
        self._entries: list[_Entry] = []
        self._next_ident = 0
        self._floor_z_m: float | None = None

    def obstacles(self) -> list[Obstacle]:
        """The remembered volumes, named ``map{id}`` (``_a``/``_b`` when a cluster was cut)."""
        return [volume for entry in self._entries for volume in entry.volumes]

    def points_m(self) -> list[np.ndarray]:
        """Each remembered object's points (M_i, 3) [m], world."""
        return [entry.points_m for entry in self._entries]

    def update(
        self,
        view: DepthView,
        clusters: list[np.ndarray],
        robot_xy_m,
        floor_z_m: float | None = None,
    ) -> list[Obstacle]:
        """Carve what ``view`` sees free, merge ``clusters`` (world points seen in it), drop
        emptied objects and refit; ``robot_xy_m`` centres the frozen zone, ``floor_z_m`` is
        the floor's height (None keeps the last one given). Returns :meth:`obstacles`."""
        robot_xy = np.asarray(robot_xy_m, dtype=float).reshape(-1)
        if robot_xy.shape != (2,):
            raise PerceptionError(f"robot_xy_m must be (x, y) [m], got shape {robot_xy.shape}")
        pose_matrix(view.world_from_camera)  # checked before anything changes
        clusters = [check_points(c, "cluster points") for c in clusters]
        if floor_z_m is not None:
            self._floor_z_m = float(floor_z_m)
        changed = self._carve(view, robot_xy)
        changed |= self._associate(clusters)
        self._entries = [e for e in self._entries if len(e.points_m) >= self.params.min_points]
        self._refit(changed)
        self._refit(self._absorb_contained())
        return self.obstacles()

    def _refit(self, changed: set[int]) -> None:
        for entry in self._entries:
            if entry.ident in changed or not entry.volumes:
                entry.volumes = fit_cluster(
                    entry.points_m, f"map{entry.ident}", self._floor_z_m, self.params.fit
                )

    def _absorb_contained(self) -> set[int]:
        """Merge each object lying within reach of another's volume into it; ids changed."""
        changed = set()
        reach = self.params.association_distance_m
        for entry in list(self._entries):
            for other in self._entries:
                if other is entry or not other.volumes:
                    continue
                outside = np.min([outside_distance_m(v, entry.points_m) for v in other.volumes],
                                 axis=0)
                if (outside <= reach).all():
                    other.points_m = _thin(np.vstack([entry.points_m, other.points_m]),
                                           self.params.voxel_m)
                    self._entries.remove(entry)
                    changed.add(other.ident)
                    break
        return changed

    def _carve(self, view: DepthView, robot_xy: np.ndarray) -> set[int]:
        """Remove the points the view sees free outside the frozen zone; ids changed."""
        changed = set()
        for entry in self._entries:
            params = self.params
            free = view.seen_free(entry.points_m, params.free_margin_m, params.free_sigmas)
            near = np.hypot(*(entry.points_m[:, :2] - robot_xy).T) <= params.frozen_radius_m
            free &= ~near
            if free.any():
                entry.points_m = entry.points_m[~free]
                changed.add(entry.ident)
        return changed

    def _associate(self, clusters: list[np.ndarray]) -> set[int]:
        """Merge each cluster into the objects it touches, or start a new one; ids changed."""
        changed = set()
        for cluster in clusters:
            if len(cluster) == 0:
                continue
            tree = cKDTree(cluster)
            reach = self.params.association_distance_m
            touching = [e for e in self._entries if _touches(tree, e.points_m, reach)]
            if len(touching) == 1 and _all_inside(touching[0].volumes, cluster):
                # Seen again where it was: its volume holds the new points already, so the
                # points are added without a refit (the refit would only move the fit by noise).
                touching[0].points_m = _thin(np.vstack([touching[0].points_m, cluster]),
                                             self.params.voxel_m)
                continue
            if touching:
                keep = touching[0]
                merged = np.vstack([*(e.points_m for e in touching), cluster])
                self._entries = [e for e in self._entries if e not in touching[1:]]
            else:
                keep = _Entry(ident=self._next_ident, points_m=np.zeros((0, 3)))
                self._next_ident += 1
                self._entries.append(keep)
                merged = cluster
            keep.points_m = _thin(merged, self.params.voxel_m)
            changed.add(keep.ident)
        return changed


def _touches(tree: cKDTree, points_m: np.ndarray, distance_m: float) -> bool:
    """Whether any of the points is within ``distance_m`` of a point in the tree (first
    the bounding boxes, which rule most pairs out without a query)."""
    if len(points_m) == 0:
        return False
    low, high = tree.mins - distance_m, tree.maxes + distance_m
    near = np.all((points_m >= low) & (points_m <= high), axis=1)
    if not near.any():
        return False
    return bool(np.isfinite(tree.query(points_m[near], distance_upper_bound=distance_m)[0]).any())


def _all_inside(volumes: list[Obstacle], points_m: np.ndarray) -> bool:
    """Whether the volumes hold every point (to 1e-9 m)."""
    if not volumes:
        return False
    return bool((np.min([outside_distance_m(v, points_m) for v in volumes], axis=0) <= 1e-9).all())


def _thin(points_m: np.ndarray, voxel_m: float) -> np.ndarray:
    """One point per voxel, the last one given (the newest: clusters are appended after
    the remembered points); measured points, not averages, so thinning again keeps them."""
    keys = voxel_keys(points_m, voxel_m)
    _, last_from_end = np.unique(keys[::-1], return_index=True)
    return points_m[np.sort(len(keys) - 1 - last_from_end)]
