"""One live numpy array over a pinocchio vector of placements (`data.oMi`, `data.oMf`,
`geom_data.oMg`).

pinocchio keeps such a vector as one contiguous block of SE3 objects, each 12 doubles: the
rotation column-major (9), then the translation (3). The Python bindings hand out a view
per element (`oMg[i].rotation`, `.translation`), which a compiled kernel could only take as
a tuple of arrays, and unboxing a tuple of 18 + 18 views cost the collision cull about
5 us per call, more than its arithmetic. :func:`placement_view` returns the whole block as
one (n, 12) array instead: row i is [R[:, 0], R[:, 1], R[:, 2], t] of element i, read at
the moment it is read (pinocchio writes the block in place; it is never reallocated for a
given data object).

The layout is pinocchio's, not a documented interface: the view is built only after every
element's address has been checked against it (:class:`PlacementLayoutError` otherwise).
The view does not own its memory: whoever holds it holds the data object too.
"""

from __future__ import annotations

import numpy as np

from robot.exceptions import RobotError

#: Doubles per placement: the column-major rotation (0:9), then the translation (9:12).
PLACEMENT_SIZE = 12


class PlacementLayoutError(RobotError):
    """The placements are not one block of 12 contiguous doubles each."""


def placement_view(placements) -> np.ndarray:
    """A live, read-only (n, 12) float64 view of the pinocchio placement vector `placements`
    (a `StdVec_SE3` such as `geom_data.oMg`; keep its data object alive as long as the view).
    Raises :class:`PlacementLayoutError` if the vector is not laid out as
    the module docstring says."""
    n = len(placements)
    if n == 0:
        return np.zeros((0, PLACEMENT_SIZE))
    first = placements[0].rotation
    stride = PLACEMENT_SIZE * first.itemsize
    base = first.ctypes.data
    for i in range(n):
        rotation, translation = placements[i].rotation, placements[i].translation
        if (
            rotation.ctypes.data != base + i * stride
            or translation.ctypes.data != base + i * stride + 9 * first.itemsize
            or not rotation.flags.f_contiguous
            or rotation.dtype != np.float64
        ):
            raise PlacementLayoutError(
                f"placement {i} does not lie at {i} x {stride} bytes after the first with its "
                "rotation column-major before the translation; use the per-element views "
                "(placements[i].rotation, placements[i].translation) instead"
            )
    return np.lib.stride_tricks.as_strided(
        first, shape=(n, PLACEMENT_SIZE), strides=(stride, first.itemsize), writeable=False
    )


__all__ = ["PLACEMENT_SIZE", "PlacementLayoutError", "placement_view"]
