"""The geometry of an obstacle's body: its world axis and vertices, z extent and footprint.

:class:`ObstacleGeometry` is the part of :class:`scenes.model.Obstacle` that computes where
the body is; the obstacle's fields (shape, pos, yaw, size, radius, length, axis, mesh_file,
scale) are documented there, with the frames.
"""

from __future__ import annotations

import math

import numpy as np

from scenes import footprint
from scenes.exceptions import SceneError
from scenes.mesh import load_mesh

_CIRCLE_SEGMENTS = 64  # polygon sides used to bound a tilted cylinder's end discs


class ObstacleGeometry:
    """Geometry of an obstacle's body, mixed into :class:`scenes.model.Obstacle`.

    Holds no fields of its own: every method reads the obstacle's.
    """

    def axis_world(self) -> np.ndarray:
        """Unit symmetry axis in world coordinates, ``Rz(yaw) @ axis``. # (3,)"""
        return footprint.rotation_z(self.yaw) @ np.array(self.axis)

    def vertices_world(self) -> np.ndarray:
        """Mesh vertices scaled, yawed and translated into the world, in [m]. # (n, 3)"""
        if self.shape != "mesh" or self.mesh_file is None:
            raise SceneError(f"obstacle {self.name!r} is a {self.shape}, not a mesh")
        vertices, _ = load_mesh(self.mesh_file)
        rot = footprint.rotation_z(self.yaw)
        return (vertices * np.array(self.scale)) @ rot.T + np.array(self.pos)

    def faces(self) -> np.ndarray:
        """Mesh faces as vertex indices into :meth:`vertices_world`. # (m, 3), read-only"""
        if self.shape != "mesh" or self.mesh_file is None:
            raise SceneError(f"obstacle {self.name!r} is a {self.shape}, not a mesh")
        return load_mesh(self.mesh_file)[1]

    def z_extent(self) -> tuple[float, float]:
        """Lowest and highest z of the obstacle's body in [m]."""
        z = self.pos[2]
        if self.shape == "box":
            half = 0.5 * self.size[2]
        elif self.shape == "sphere":
            half = self.radius
        elif self.shape in ("cylinder", "capsule"):
            az = abs(float(self.axis[2]))  # yaw does not change the z component
            half = 0.5 * self.length * az
            if self.shape == "capsule":
                half += self.radius
            else:
                half += self.radius * math.sqrt(max(0.0, 1.0 - az * az))
        else:
            vz = self.vertices_world()[:, 2]
            return float(vz.min()), float(vz.max())
        return z - half, z + half

    def footprint_overlaps(self, polygon_xy: np.ndarray) -> bool:
        """Whether the obstacle's vertical projection overlaps a convex polygon ``(k, 2)``.

        Exact for boxes, spheres, capsules and vertical cylinders. A tilted cylinder's
        projection is bounded by the hull of polygons circumscribing its end discs (at most
        0.12 % of the radius too large); a mesh is replaced by its convex hull.
        """
        pos_xy = np.array(self.pos[:2])
        if self.shape == "box":
            corners = footprint.rectangle_corners(pos_xy, self.yaw, *self.size[:2])
            return footprint.convex_polygons_overlap(corners, polygon_xy)
        if self.shape in ("sphere", "capsule"):
            half = 0.0 if self.shape == "sphere" else 0.5 * self.length
            a = self.axis_world()[:2] * half
            distance = footprint.segment_polygon_distance(pos_xy - a, pos_xy + a, polygon_xy)
            return distance < self.radius - footprint.TOLERANCE_M
        if self.shape == "cylinder":
            axis = self.axis_world()
            if np.hypot(axis[0], axis[1]) < 1e-12:  # vertical: a disc
                distance = footprint.segment_polygon_distance(pos_xy, pos_xy, polygon_xy)
                return distance < self.radius - footprint.TOLERANCE_M
            return footprint.convex_polygons_overlap(self._tilted_cylinder_hull(), polygon_xy)
        hull = footprint.convex_hull_2d(self.vertices_world()[:, :2])
        return footprint.convex_polygons_overlap(hull, polygon_xy)

    def intersects_vertical_prism(self, polygon_xy: np.ndarray, z_min: float, z_max: float) -> bool:
        """Whether the obstacle meets the prism ``polygon_xy x [z_min, z_max]`` (in [m]).

        Tested as footprint overlap plus z-extent overlap: exact for boxes and vertical
        cylinders, conservative (may report an overlap that is not there) for round or
        tilted bodies whose top or bottom lies outside ``[z_min, z_max]``, and for meshes.
        """
        low, high = self.z_extent()
        if high <= z_min + footprint.TOLERANCE_M or low >= z_max - footprint.TOLERANCE_M:
            return False
        return self.footprint_overlaps(polygon_xy)

    def _tilted_cylinder_hull(self) -> np.ndarray:
        axis = self.axis_world()
        u = np.cross(axis, [0.0, 0.0, 1.0])
        u /= np.linalg.norm(u)
        v = np.cross(axis, u)
        theta = np.linspace(0.0, 2.0 * np.pi, _CIRCLE_SEGMENTS, endpoint=False)
        # A regular polygon with this circumradius contains the circle of the given radius.
        r = self.radius / math.cos(math.pi / _CIRCLE_SEGMENTS)
        ring = r * (np.outer(np.cos(theta), u) + np.outer(np.sin(theta), v))  # (N, 3)
        center = np.array(self.pos)
        ends = [center + s * 0.5 * self.length * axis for s in (-1.0, 1.0)]
        points = np.vstack([end + ring for end in ends])[:, :2]
        return footprint.convex_hull_2d(points)
