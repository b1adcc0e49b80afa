"""Is a foothold on free floor, and does the swing leg clear the obstacles? Fast, batched.

The step planner (:mod:`planner.astar_footsteps`) asks these questions for every candidate
step, so the obstacles are preprocessed once into :class:`ObstacleMap`:

* Each obstacle becomes a horizontal *shape*: a convex polygon (1 vertex: a point, 2: a
  segment) swept by a radius, plus its z-extent (:meth:`scenes.Obstacle.z_extent`): a box
  is its yawed rectangle, a sphere or vertical cylinder a point with its radius, a capsule
  its axis segment projected on the floor with its radius, a tilted cylinder the hull of
  its end discs, a mesh the hull of its vertices. Exactly the footprints of
  :meth:`scenes.Obstacle.footprint_overlaps`.
* A sole (the rectangle from :data:`~planner.step_over.SOLE_BACK_M` behind to
  :data:`~planner.step_over.SOLE_FRONT_M` ahead of the sole frame,
  :data:`~planner.step_over.SOLE_WIDTH_M` wide) is tested against a shape by an exact,
  vectorised rectangle-polygon distance (separating axes, then vertex-edge distances):
  they collide when the distance is below the shape's radius plus a margin
  (:mod:`planner.sole_geometry`). A bounding-box
  test per shape skips the far ones.
* A 2-D distance field (``scipy.ndimage.distance_transform_edt`` on a conservative raster
  of the obstacles, :data:`DEFAULT_CELL_M` cells) gives the clearance of a foothold for the
  planner's cost, and a raster of where a foot centre can never be gives a quick
  connectivity test (:attr:`ObstacleMap.connectivity`).

Foothold: the sole with :data:`~planner.step_over.SOLE_MARGIN_M` around it lies on free
floor when no obstacle whose z-extent starts below :data:`FOOTHOLD_COLUMN_HEIGHT_M` (the
stance leg's ankle and shank stand on the foothold up to the knee, 0.085 + 0.42 m above
the sole) overlaps it; an obstacle entirely above (a high bar) does not block the foothold.

Swing (:meth:`ObstacleMap.swing_collisions`): the foot and lower leg are approximated by
the sole rectangle (with a smaller margin) extruded from the sole up to
:data:`LOWER_LEG_HEIGHT_M` above it (the shank, radius 0.05 m, stays above the sole's
outline in a nominal swing), sampled at a few points of the nominal swing path; an obstacle
collides when its footprint overlaps and its z-extent meets that column. The thigh and
upper body are left to the whole-body collision avoidance.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from planner.connectivity import WallConnectivity
from planner.exceptions import PlanningError
from planner.footprint_kernels import PackedShapes, pack_shapes, placeable_steps, sole_collisions
from planner.geodesic import (
    FOOTHOLD_COLUMN_HEIGHT_M,
    GEODESIC_STRETCH,
    UPPER_BODY_LOW_M,
    UPPER_BODY_RADIUS_M,
    geodesic_raster,
)
from planner.sole_geometry import (
    SOLE_CENTRE_FORWARD_M,
    SOLE_CIRCUMRADIUS_M,
    SOLE_HALF_LENGTH_M,
    SOLE_HALF_WIDTH_M,
    ObstacleShape,
    obstacle_shape,
    points_shape_distance,
    rectangles_shape_distance,
    shape_edges,
    sole_centres,
    sole_polygon,
    soles_apart,
    soles_apart_centred,
)
from planner.step_over import (
    MAX_SWING_SOLE_HEIGHT_M,
    SOLE_MARGIN_M,
)
from scenes import Obstacle
from scenes import footprint as fp

LOWER_LEG_HEIGHT_M = 0.505  # top of the swept lower-leg column above the sole [m]
SWING_MARGIN_M = 0.01  # margin of the swept sole [m]
# The feet themselves: a foothold's sole keeps this gap to the stance sole, and the swept
# swing sole the same [m]. The controller's self-collision criterion acts within the
# activation distance (5 cm) and then pulls the swing foot off its reference (the
# prediction's task error); with 2.5 / 2 cm turning steps grazed the stance foot's toe in
# MuJoCo. 4 cm still admits the parallel stance at 0.16 m between the sole frames.
FOOT_GAP_M = 0.04
SWING_FOOT_GAP_M = 0.04
DEFAULT_CELL_M = 0.02  # distance field resolution [m]
#: Raster origins lie on multiples of this [m] (of the 2 cm cells and of the 5 cm cells of
#: the geodesic heuristic alike).
GRID_ALIGN_M = 0.1
GRID_PADDING_M = 1.0  # free floor around start, goal and obstacles in the grids [m]
_NO_RASTER = np.zeros(0, dtype=bool)  # sole_collisions' "no raster"
APART_SLACK_M = 1e-9  # placeable_steps' rounding slack of its bound of the feet's gap [m]
_NO_COLUMN = np.zeros(0)  # sole_collisions' "no z-extent"


class ObstacleMap:
    """Obstacles preprocessed for batched foothold and swing checks.

    Args:
        obstacles: The obstacles (world frame).
        sole_margin_m: Free floor required around a foothold's sole [m].
        swing_margin_m: Margin of the swept sole in the swing check [m].
        cell_m: Resolution of the distance field and the connectivity raster [m].
        region: (x_min, y_min, x_max, y_max) that the grids must cover [m]; they also cover
            every obstacle, all padded by :data:`GRID_PADDING_M`.
    """

    def __init__(
        self,
        obstacles: tuple[Obstacle, ...] | list[Obstacle],
        *,
        sole_margin_m: float = SOLE_MARGIN_M,
        swing_margin_m: float = SWING_MARGIN_M,
        cell_m: float = DEFAULT_CELL_M,
        region: tuple[float, float, float, float] | None = None,
    ) -> None:
        if not (math.isfinite(cell_m) and cell_m > 0.0):
            raise PlanningError(f"cell_m must be finite and > 0 m, got {cell_m!r}")
        self.obstacles = tuple(obstacles)
        self.shapes = tuple(obstacle_shape(o) for o in self.obstacles)
        self.sole_margin_m = float(sole_margin_m)
        self.swing_margin_m = float(swing_margin_m)
        self.cell_m = float(cell_m)
        n = len(self.shapes)
        self._edges = tuple(shape_edges(s) for s in self.shapes)
        self._packed = pack_shapes(self.shapes, self._edges)
        bbox = self._packed.bbox  # (n, 4)
        self._blocks_foothold = self._packed.z[:, 0] < FOOTHOLD_COLUMN_HEIGHT_M
        boxes = [bbox[:, :2].min(axis=0), bbox[:, 2:].max(axis=0)] if n else []
        if region is not None:
            boxes = (
                [np.minimum(boxes[0], region[:2]), np.maximum(boxes[1], region[2:])]
                if n
                else [
                    np.array(region[:2], float),
                    np.array(region[2:], float),
                ]
            )
        if not boxes:
            boxes = [np.zeros(2), np.zeros(2)]
        # (2,) cell (0, 0) corner, on a fixed world grid of GRID_ALIGN_M: rasters of
        # different regions then agree cell for cell, so a query's answer does not depend
        # on which region the cached map was built for (it did: the slalom's feet were
        # placeable on one raster and not on the other, 2 cm shifted)
        self.origin = np.floor((np.asarray(boxes[0], float) - GRID_PADDING_M) / GRID_ALIGN_M)
        self.origin *= GRID_ALIGN_M
        top = np.asarray(boxes[1], float) + GRID_PADDING_M
        self.shape_cells = tuple(int(v) for v in np.ceil((top - self.origin) / self.cell_m))
        self._ox, self._oy = float(self.origin[0]), float(self.origin[1])
        self._every = np.ones(n, dtype=bool)
        nx, ny = self.shape_cells
        self._raster = np.array([self._ox, self._oy, self.cell_m, nx, ny], dtype=float)
        # the last geodesic raster (goal key, distances, cell) and its headings (ux, uy)
        self._geodesic_cache: tuple | None = None
        self._heading_cache: tuple | None = None
        self._flat_cache: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        self._geodesic_last: tuple | None = None
        self._cost_rasters: tuple | None = None  # (geodesic, cost_rasters) of the last goal
        self._step_maps: tuple | None = None  # placeable_steps' rasters, on first use
        self._step_checks: tuple | None = None  # its last checks (their key, the array)
        self._build_grids()

    # ----------------------------------------------------------------------------------
    # Grids

    def _build_grids(self) -> None:
        h = self.cell_m
        nx, ny = self.shape_cells
        occupied = np.zeros((nx, ny), dtype=bool)  # foothold-blocking obstacles, conservative
        swept = np.zeros((nx, ny), dtype=bool)  # every obstacle (the swing test), conservative
        wall = np.zeros((nx, ny), dtype=bool)  # where a foot centre can never be
        body = np.zeros((nx, ny), dtype=bool)  # obstacles that reach the arms and trunk
        half_diag = 0.5 * math.sqrt(2.0) * h
        foot_reach = SOLE_HALF_WIDTH_M - half_diag
        for shape, blocks in zip(self.shapes, self._blocks_foothold, strict=True):
            lo = np.floor((np.array(shape.bbox[:2]) - h - self.origin) / h).astype(int)
            hi = np.ceil((np.array(shape.bbox[2:]) + h - self.origin) / h).astype(int)
            lo, hi = np.maximum(lo, 0), np.minimum(hi, (nx, ny))
            if np.any(hi <= lo):
                continue
            ix, iy = np.meshgrid(np.arange(lo[0], hi[0]), np.arange(lo[1], hi[1]), indexing="ij")
            centres = self.origin + (np.stack([ix.ravel(), iy.ravel()], 1) + 0.5) * h
            d = points_shape_distance(centres, shape).reshape(ix.shape)
            swept[ix, iy] |= d < half_diag
            if shape.z_high > UPPER_BODY_LOW_M:
                body[ix, iy] |= d < half_diag
            if not blocks:
                continue
            occupied[ix, iy] |= d < half_diag
            # A foot centre within half a sole width of an obstacle that neither the
            # foothold nor the swing can pass (its top above the highest swing sole):
            # the whole cell is such a place.
            if shape.z_high > MAX_SWING_SOLE_HEIGHT_M:
                wall[ix, iy] |= d < foot_reach
        self._occupied = occupied
        if occupied.any():
            self._distance = ndimage.distance_transform_edt(~occupied, sampling=h)
        else:
            self._distance = np.full((nx, ny), np.inf)
        self._wall = wall
        if body.any():
            self._body_distance = ndimage.distance_transform_edt(~body, sampling=h)
        else:
            self._body_distance = np.full((nx, ny), np.inf)
        if swept.any():
            self._swept_distance = ndimage.distance_transform_edt(~swept, sampling=h)
        else:
            self._swept_distance = np.full((nx, ny), np.inf)
        self._connectivity: WallConnectivity | None = None  # on first use

    def _cells(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        nx, ny = self.shape_cells
        ix = np.floor((np.asarray(x) - self._ox) / self.cell_m).astype(int)
        iy = np.floor((np.asarray(y) - self._oy) / self.cell_m).astype(int)
        inside = (ix >= 0) & (iy >= 0) & (ix < nx) & (iy < ny)
        return np.minimum(np.maximum(ix, 0), nx - 1), np.minimum(np.maximum(iy, 0), ny - 1), inside

    def _cell_index(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat index of the (clamped) cells of points (x, y) in the grids, and inside."""
        ix, iy, inside = self._cells(x, y)
        return ix * self.shape_cells[1] + iy, inside

    def _flat(self, name: str, grid: np.ndarray, threshold: float | None = None) -> np.ndarray:
        """``grid`` (or ``grid < threshold``, or ``grid >= -threshold`` for a negative one)
        flattened for lookups, cached (the grids do not change)."""
        key = (name, threshold)
        hit = self._flat_cache.get(key)
        if hit is None or hit[0] is not grid:
            if threshold is None:
                flat = np.ascontiguousarray(grid).ravel()
            elif threshold >= 0.0:
                flat = np.ascontiguousarray(grid < threshold).ravel()
            else:
                flat = np.ascontiguousarray(grid >= -threshold).ravel()
            hit = self._flat_cache[key] = (grid, flat)
        return hit[1]

    def _near(self, field: np.ndarray, margin: float) -> np.ndarray:
        """Flat bool raster of the cells where ``field`` puts a sole's centre within its
        circumradius plus ``margin`` plus one cell diagonal (the raster's error) of an
        obstacle: elsewhere the sole is free without an exact test."""
        threshold = SOLE_CIRCUMRADIUS_M + margin + math.sqrt(2.0) * self.cell_m
        return self._flat(f"near{id(field)}", field, threshold)

    def near_frames(self, field: np.ndarray, margin: float) -> np.ndarray:
        """:meth:`_near` for sole frames instead of sole centres: a frame is within
        `SOLE_CENTRE_FORWARD_M` of its centre, whose cell centre is then within that plus a
        cell diagonal of the frame's cell centre, and the distance field is 1-Lipschitz; so
        where this is False, so is :meth:`_near` at the centre (1 nm for the rounding)."""
        diagonal = math.sqrt(2.0) * self.cell_m
        threshold = SOLE_CIRCUMRADIUS_M + margin + 2.0 * diagonal + abs(SOLE_CENTRE_FORWARD_M)
        return self._flat(f"near_frames{id(field)}", field, threshold + 1e-9)

    def clearance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Approximate distance [m] from points to the nearest foothold-blocking obstacle
        (distance field, about one cell accurate; large outside the grid)."""
        index, inside = self._cell_index(x, y)
        return np.where(inside, self._flat("distance", self._distance).take(index), 10.0)

    def clearance_at(self, x: float, y: float) -> float:
        """:meth:`clearance` at one point (x, y) [m]."""
        nx, ny = self.shape_cells
        ix = math.floor((x - self._ox) / self.cell_m)
        iy = math.floor((y - self._oy) / self.cell_m)
        if 0 <= ix < nx and 0 <= iy < ny:
            return float(self._distance[ix, iy])
        return 10.0

    def upper_body_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance [m] of the points (x, y) from what reaches above `UPPER_BODY_LOW_M`
        (inf outside the raster): `upper_body_free` is this >= `UPPER_BODY_RADIUS_M`."""
        index, inside = self._cell_index(x, y)
        dist = self._flat("body_distance", self._body_distance)
        return np.where(inside, dist.take(index), np.inf)

    def upper_body_free(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether the upper body standing over the points (x, y) [m] keeps clear of tall
        obstacles (`UPPER_BODY_RADIUS_M` from anything reaching above `UPPER_BODY_LOW_M`)."""
        index, inside = self._cell_index(x, y)
        free = self._flat("body", self._body_distance, -UPPER_BODY_RADIUS_M)
        return ~inside | free.take(index)

    @property
    def packed_shapes(self) -> PackedShapes:
        """The shapes in the padded arrays of the compiled checks
        (:class:`planner.footprint_kernels.PackedShapes`)."""
        return self._packed

    @property
    def connectivity(self) -> WallConnectivity:
        """The connectivity test over the cells that a sole can never touch
        (:class:`planner.connectivity.WallConnectivity`), built on first use."""
        if self._connectivity is None:
            self._connectivity = WallConnectivity(self._wall, self.origin, self.cell_m)
        return self._connectivity

    def geodesic(self, goal_xy: tuple[float, float], cell_m: float = 0.05) -> np.ndarray:
        """Shortest 16-connected path length [m] from every cell of a coarse raster (cells of
        ``cell_m``, same origin) to the goal's cell (:func:`planner.geodesic.geodesic_raster`);
        inf where cut off. Paths are at most :data:`GEODESIC_STRETCH` times the
        straight distance in free space. Cached per goal. Returns the (nx, ny) array; look
        it up with :meth:`geodesic_at`."""
        gx, gy = goal_xy[0], goal_xy[1]
        last = self._geodesic_last  # the last call's goal and result
        if last is not None and last[0] == gx and last[1] == gy and last[2] == cell_m:
            return last[3]
        key = (round(goal_xy[0], 6), round(goal_xy[1], 6), cell_m)
        cached = self._geodesic_cache
        if cached is not None and cached[0] == key:
            self._geodesic_last = (gx, gy, cell_m, cached[1])
            return cached[1]
        dist = geodesic_raster(
            self.shapes, self.origin, self.shape_cells, self.cell_m, goal_xy, cell_m
        )
        self._geodesic_cache = (key, dist, cell_m)
        self._heading_cache = None
        self._geodesic_last = (gx, gy, cell_m, dist)
        return dist

    def geodesic_at(self, goal_xy, x: np.ndarray, y: np.ndarray, cell_m: float = 0.05):
        """:meth:`geodesic` looked up at points (n,); inf outside the raster."""
        dist = self.geodesic(goal_xy, cell_m)
        nx, ny = dist.shape
        ix = np.floor((np.asarray(x) - self._ox) / cell_m).astype(int)
        iy = np.floor((np.asarray(y) - self._oy) / cell_m).astype(int)
        inside = (ix >= 0) & (iy >= 0) & (ix < nx) & (iy < ny)
        index = np.minimum(np.maximum(ix, 0), nx - 1) * ny + np.minimum(np.maximum(iy, 0), ny - 1)
        return np.where(inside, self._flat("geodesic", dist).take(index), np.inf)

    def geodesic_at_point(self, goal_xy, x: float, y: float, cell_m: float = 0.05) -> float:
        """:meth:`geodesic_at` at one point."""
        dist = self.geodesic(goal_xy, cell_m)
        ix = math.floor((x - self._ox) / cell_m)
        iy = math.floor((y - self._oy) / cell_m)
        if 0 <= ix < dist.shape[0] and 0 <= iy < dist.shape[1]:
            return float(dist[ix, iy])
        return math.inf

    def _headings(self, dist: np.ndarray, cell_m: float) -> tuple[np.ndarray, np.ndarray]:
        """The smoothed downhill direction (ux, uy) of the geodesic ``dist``, cached."""
        cached = self._heading_cache
        if cached is None:
            finite = np.isfinite(dist)
            top = float(dist[finite].max()) + 1.0 if finite.any() else 1.0
            filled = np.where(finite, dist, top)
            gx, gy = np.gradient(filled, cell_m)
            norm = np.maximum(np.hypot(gx, gy), 1e-12)
            ux = ndimage.gaussian_filter(-gx / norm, 1.5, mode="nearest")
            uy = ndimage.gaussian_filter(-gy / norm, 1.5, mode="nearest")
            cached = self._heading_cache = (ux, uy)
        return cached

    def path_headings(self, goal_xy, x: np.ndarray, y: np.ndarray, cell_m: float = 0.05):
        """Direction [rad] in which the shortest path around tall obstacles leaves the
        points (x, y) (n,) for the goal: straight at the goal where the geodesic is about as
        long as the straight line (within its raster stretch), the smoothed downhill
        direction of :meth:`geodesic` where it detours, blended in between; straight at the
        goal where the geodesic is undefined (cut off, outside the raster)."""
        return self.path_headings_and_geodesic(goal_xy, x, y, cell_m, False)[0]

    def path_headings_and_geodesic(self, goal_xy, x, y, cell_m: float, with_geodesic: bool):
        """(:meth:`path_headings`, :meth:`geodesic_at` or None) at the points (x, y)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        dist = self.geodesic(goal_xy, cell_m)
        ux, uy = self._headings(dist, cell_m)
        nx, ny = dist.shape
        ix = np.floor((x - self._ox) / cell_m).astype(int)
        iy = np.floor((y - self._oy) / cell_m).astype(int)
        inside = (ix >= 0) & (iy >= 0) & (ix < nx) & (iy < ny)
        ix, iy = np.minimum(np.maximum(ix, 0), nx - 1), np.minimum(np.maximum(iy, 0), ny - 1)
        index = ix * ny + iy
        geo = self._flat("geodesic", dist).take(index)
        cx = self._ox + (ix + 0.5) * cell_m
        cy = self._oy + (iy + 0.5) * cell_m
        straight = np.hypot(goal_xy[0] - cx, goal_xy[1] - cy)
        excess = (geo - straight) / np.maximum(straight, 0.2)
        detour = np.minimum(1.0, np.maximum(0.0, (excess - (GEODESIC_STRETCH - 1.0)) / 0.05))
        detour = np.where(inside & np.isfinite(geo), detour, 0.0)
        dx, dy = goal_xy[0] - x, goal_xy[1] - y
        d = np.maximum(np.hypot(dx, dy), 1e-9)
        vx = (1.0 - detour) * dx / d + detour * self._flat("heading_x", ux).take(index)
        vy = (1.0 - detour) * dy / d + detour * self._flat("heading_y", uy).take(index)
        return np.arctan2(vy, vx), np.where(inside, geo, np.inf) if with_geodesic else None

    def cost_rasters(self, goal_xy, cell_m: float, geodesic: bool = True) -> tuple:
        """The rasters that price a step (:func:`planner.astar_cost_kernel.child_costs`):
        (clearance (flat), its raster (x0, y0, cell, nx, ny), :meth:`geodesic` to the goal,
        its heading x and y (flat), their raster); without ``geodesic`` (no heading term, no
        grid heuristic) the last three are placeholders. The last one is kept."""
        if not geodesic:
            empty = np.zeros(1)
            placeholder = np.array([self._ox, self._oy, cell_m, 1.0, 1.0])
            distance = self._flat("distance", self._distance)
            return distance, self._raster, empty, empty, empty, placeholder
        dist = self.geodesic(goal_xy, cell_m)
        cached = self._cost_rasters
        if cached is None or cached[0] is not dist:
            ux, uy = self._headings(dist, cell_m)
            geo_raster = np.array([self._ox, self._oy, cell_m, *dist.shape], dtype=float)
            rasters = (
                self._flat("distance", self._distance),
                self._raster,
                self._flat("geodesic", dist),
                self._flat("heading_x", ux),
                self._flat("heading_y", uy),
                geo_raster,
            )
            cached = self._cost_rasters = (dist, rasters)
        return cached[1]

    def path_heading_at(self, goal_xy, x: float, y: float, cell_m: float = 0.05) -> float:
        """:meth:`path_headings` at one point (the same arithmetic on floats)."""
        dist = self.geodesic(goal_xy, cell_m)
        ux, uy = self._headings(dist, cell_m)
        nx, ny = dist.shape
        ix = math.floor((x - self._ox) / cell_m)
        iy = math.floor((y - self._oy) / cell_m)
        inside = 0 <= ix < nx and 0 <= iy < ny
        ix, iy = min(max(ix, 0), nx - 1), min(max(iy, 0), ny - 1)
        geo = float(dist[ix, iy])
        cx = self._ox + (ix + 0.5) * cell_m
        cy = self._oy + (iy + 0.5) * cell_m
        straight = float(np.hypot(goal_xy[0] - cx, goal_xy[1] - cy))
        detour = 0.0
        if inside and math.isfinite(geo):
            excess = (geo - straight) / max(straight, 0.2)
            detour = min(1.0, max(0.0, (excess - (GEODESIC_STRETCH - 1.0)) / 0.05))
        dx, dy = goal_xy[0] - x, goal_xy[1] - y
        d = max(float(np.hypot(dx, dy)), 1e-9)
        vx = (1.0 - detour) * dx / d + detour * float(ux[ix, iy])
        vy = (1.0 - detour) * dy / d + detour * float(uy[ix, iy])
        return math.atan2(vy, vx)

    # ----------------------------------------------------------------------------------
    # Checks

    def _collisions(
        self,
        x: np.ndarray,
        y: np.ndarray,
        yaw: np.ndarray,
        margin: float,
        z_low: np.ndarray | None,
        z_high: np.ndarray | None,
        candidates: np.ndarray,
        field: np.ndarray | None,
        cos_sin: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """(n, n_shapes) bool: sole rectangle of frame (x, y, yaw) within ``margin`` of a
        shape (among ``candidates`` (n_shapes,) bool), with z-overlap when z is given.

        ``field`` is the distance field of the candidates' raster: soles whose centre it
        puts farther than the circumradius plus margin (less the raster's error, one cell
        diagonal) from every candidate are free without an exact test; None: test all.
        ``cos_sin``: cos and sin of ``yaw`` when already known."""
        n = len(x)
        if n == 0 or not candidates.any():
            return np.zeros((n, len(self.shapes)), dtype=bool)
        c, s = cos_sin if cos_sin is not None else (np.cos(yaw), np.sin(yaw))
        near = _NO_RASTER if field is None else self._near(field, margin)
        use_z = z_low is not None
        if not use_z:
            z_low = z_high = _NO_COLUMN
        return sole_collisions(
            x, y, c, s, margin, z_low, z_high, use_z, fp.TOLERANCE_M, candidates, near,
            self._raster, self._packed,
        )  # fmt: skip

    def step_checks(self, gaps, need: float) -> tuple[np.ndarray, tuple]:
        """(checks, maps) of :func:`planner.footprint_kernels.placeable_steps` for the gaps
        ``gaps`` (foothold, swing) [m] and the upper body's distance ``need`` [m] (see
        :meth:`placeable_steps`), the last ones kept (the same for almost every expansion)."""
        if self._step_maps is None:  # the same for every expansion
            self._step_maps = (
                self._blocks_foothold,
                self._near(self._distance, self.sole_margin_m),
                self._near(self._swept_distance, self.swing_margin_m),
                self._flat("body_distance", self._body_distance),
                self._raster,
                self.near_frames(self._swept_distance, self.swing_margin_m),
            )
        key = (gaps[0], gaps[1], need)
        if self._step_checks is None or self._step_checks[0] != key:
            checks = np.array(
                [gaps[0], gaps[1], self.sole_margin_m, self.swing_margin_m, need,
                 LOWER_LEG_HEIGHT_M, fp.TOLERANCE_M, APART_SLACK_M],
            )  # fmt: skip
            self._step_checks = (key, checks)
        return self._step_checks[1], self._step_maps

    def placeable_steps(self, stance, cx, cy, cyaw, cos_c, sin_c, lift, line, z_line, gaps, need):
        """The candidate steps (k,) from the stance sole frame ``stance`` (x, y, yaw) to the
        sole frames (cx, cy, cyaw) (cos/sin of cyaw given) that can be placed, and the
        obstacles that their nominal swings from ``lift`` (x, y, yaw) meet: (indices (q,),
        hits (q, n_shapes) bool), by :func:`planner.footprint_kernels.placeable_steps`.

        Placed: the upper body over the point between the feet (and halfway from there
        to the stance foot) at least ``need`` [m] from what reaches above
        `UPPER_BODY_LOW_M`; the sole ``gaps[0]`` [m] from the stance sole and on free floor
        (:meth:`footholds_free`); the nominal swing's soles at the fractions ``line`` (n,)
        of the step ``gaps[1]`` from the stance sole. Hits: :meth:`swing_collisions` of
        those soles at heights ``z_line`` (n,) [m]."""
        x, y, yaw = stance
        checks, maps = self.step_checks(gaps, need)
        trig = np.array([x, y, yaw, math.cos(yaw), math.sin(yaw)])
        return placeable_steps(
            trig, cx, cy, cyaw, cos_c, sin_c, np.array(lift, dtype=float), line, z_line, checks,
            maps, self._packed,
        )  # fmt: skip

    def foothold_collisions(self, x, y, yaw) -> np.ndarray:
        """(n, n_shapes) bool: which obstacles block each foothold (sole plus margin)."""
        x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
        return self.foothold_collisions_trig(x, y, yaw, np.cos(yaw), np.sin(yaw))

    def foothold_collisions_trig(self, x, y, yaw, c, s) -> np.ndarray:
        """:meth:`foothold_collisions` of float arrays (n,), with cos and sin of ``yaw``."""
        return self._collisions(
            x, y, yaw, self.sole_margin_m, None, None, self._blocks_foothold, self._distance, (c, s)
        )

    def footholds_free(self, x, y, yaw) -> np.ndarray:
        """(n,) bool: the soles at sole frames (x, y, yaw) [m, m, rad] lie on free floor."""
        return ~self.foothold_collisions(x, y, yaw).any(axis=1)

    def footholds_free_trig(self, x, y, yaw, c, s) -> np.ndarray:
        """:meth:`footholds_free` of float arrays (n,), with cos and sin of ``yaw`` given."""
        return ~self.foothold_collisions_trig(x, y, yaw, c, s).any(axis=1)

    def swing_collisions(self, x, y, yaw, z_sole) -> np.ndarray:
        """(n, n_shapes) bool: obstacles met by the swept foot and lower leg.

        Args:
            x, y, yaw: Sole frame samples along the swing, (n,) [m, m, rad].
            z_sole: Sole height at each sample [m], (n,).
        """
        x, y, yaw, z = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw, z_sole))
        return self.swing_collisions_trig(x, y, yaw, z, np.cos(yaw), np.sin(yaw))

    def swing_collisions_trig(self, x, y, yaw, z, c, s) -> np.ndarray:
        """:meth:`swing_collisions` of float arrays (n,), with cos and sin of ``yaw`` given."""
        return self._collisions(
            x,
            y,
            yaw,
            self.swing_margin_m,
            z,
            z + LOWER_LEG_HEIGHT_M,
            self._every,
            self._swept_distance,
            (c, s),
        )


__all__ = [
    "DEFAULT_CELL_M",
    "GEODESIC_STRETCH",
    "FOOTHOLD_COLUMN_HEIGHT_M",
    "FOOT_GAP_M",
    "SWING_FOOT_GAP_M",
    "LOWER_LEG_HEIGHT_M",
    "SWING_MARGIN_M",
    "SOLE_CENTRE_FORWARD_M",
    "SOLE_HALF_LENGTH_M",
    "ObstacleMap",
    "ObstacleShape",
    "obstacle_shape",
    "points_shape_distance",
    "rectangles_shape_distance",
    "sole_centres",
    "sole_polygon",
    "soles_apart",
    "soles_apart_centred",
]
