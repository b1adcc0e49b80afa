"""Can a foot get to the goal at all? The A* planner's conservative connectivity test.

The raster of "wall" cells (`planner.foothold_validity.ObstacleMap`): cells that a sole
centre can never touch, of obstacles that neither a foothold nor a swing can pass. A foot
centre moves continuously over the other cells, so when none of the cells near the goal
shares an 8-connected component with the feet, no sequence of steps reaches it. The test
may be restricted to a box (the search region, which the search never leaves): cells
outside it count as walls, since a search that cannot leave the box cannot use them.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

#: The 8-neighbourhood of the labels.
_EIGHT = np.ones((3, 3), dtype=int)
#: How far beyond the A* search region the test lets foot centres go [m] (sole centre
#: offsets, swings bowing out by dy <= 0.12 m): generous, so that it stays conservative.
REGION_MARGIN_M = 0.3


class WallConnectivity:
    """Connected components of the free cells of a wall raster (module docstring).

    Args:
        wall: (nx, ny) True where a foot centre can never be.
        origin: (2,) world position of the raster's corner [m].
        cell_m: Cell size [m].
    """

    def __init__(self, wall: np.ndarray, origin: np.ndarray, cell_m: float) -> None:
        self.wall = wall
        self.ox, self.oy = float(origin[0]), float(origin[1])
        self.cell_m = cell_m
        self._labels: np.ndarray | None = None  # the whole raster's, on first use
        self._box: tuple | None = None  # (cell box, labels) of the last box asked

    def connected(
        self,
        starts_xy: np.ndarray,
        goal_xy: tuple[float, float],
        radius_m: float,
        within: tuple[float, float, float, float] | None = None,
    ) -> bool:
        """Whether a foot centre could get from ``starts_xy`` (n, 2) to within ``radius_m``
        [m] of ``goal_xy``, staying inside the box ``within`` (x0, y0, x1, y1) [m] if given.
        Conservative: False only when every cell near the goal is cut off from the starts
        by walls or by the box; True also when a start or the goal lies outside the raster
        or the box, or every start on a wall (the search decides)."""
        labels, (i0, j0) = self._labels_in(within)
        nx, ny = labels.shape
        h = self.cell_m
        ix = np.floor((starts_xy[:, 0] - self.ox) / h).astype(int) - i0
        iy = np.floor((starts_xy[:, 1] - self.oy) / h).astype(int) - j0
        if np.any((ix < 0) | (iy < 0) | (ix >= nx) | (iy >= ny)):
            return True
        start_labels = {int(v) for v in labels[ix, iy] if v > 0}
        if not start_labels:
            return True
        gx = math.floor((goal_xy[0] - self.ox) / h) - i0
        gy = math.floor((goal_xy[1] - self.oy) / h) - j0
        if not (0 <= gx < nx and 0 <= gy < ny):
            return True
        r = int(math.ceil(radius_m / h)) + 1
        x0, x1 = max(gx - r, 0), min(gx + r + 1, nx)
        y0, y1 = max(gy - r, 0), min(gy + r + 1, ny)
        ii, jj = np.meshgrid(np.arange(x0, x1) + i0, np.arange(y0, y1) + j0, indexing="ij")
        cx, cy = self.ox + (ii + 0.5) * h, self.oy + (jj + 0.5) * h
        near = np.hypot(cx - goal_xy[0], cy - goal_xy[1]) <= radius_m + h
        return bool(np.isin(labels[x0:x1, y0:y1][near], list(start_labels)).any())

    def _labels_in(self, within) -> tuple[np.ndarray, tuple[int, int]]:
        """(component labels of the free cells, the first cell's index) over the whole
        raster, or over the cells whose centres lie in the box ``within``."""
        if within is None:
            if self._labels is None:
                self._labels = ndimage.label(~self.wall, structure=_EIGHT)[0]
            return self._labels, (0, 0)
        h, (nx, ny) = self.cell_m, self.wall.shape
        i0 = min(max(math.ceil((within[0] - self.ox) / h - 0.5), 0), nx)
        j0 = min(max(math.ceil((within[1] - self.oy) / h - 0.5), 0), ny)
        i1 = min(max(math.floor((within[2] - self.ox) / h - 0.5) + 1, i0), nx)
        j1 = min(max(math.floor((within[3] - self.oy) / h - 0.5) + 1, j0), ny)
        key = (i0, j0, i1, j1)
        if self._box is None or self._box[0] != key:
            self._box = (key, ndimage.label(~self.wall[i0:i1, j0:j1], structure=_EIGHT)[0])
        return self._box[1], (i0, j0)


__all__ = ["REGION_MARGIN_M", "WallConnectivity"]
