"""Edge-preserving smoothing of a depth image, before it becomes a point cloud.

Why: the fitted volumes must contain every point, so their size follows the cloud's
extreme points, and the sensor's noise (sigma = k z^2, 1 cm at 2.3 m) puts the extremes 3
to 4 sigma outside the true surface: without smoothing the 5 cm thick test bar came out
at three times its volume. The 1 cm voxel average does not help where the noise is larger
than a voxel. Averaging each pixel with its neighbours on the same surface divides sigma by
about the square root of their number (a 5 x 5 window: about 5) before the points are made.

How: a range-gated box filter (a bilateral filter with box kernels), separable: a pass
along the rows, then one along the columns, each replacing a valid pixel by the mean of the
valid pixels among the ``window_px`` around it whose original depth is within
``gate_m + gate_sigmas k z^2`` of its own (5 + 5 pixels cost 10 shifted copies of the image
for a 5 x 5 average). Neighbours across a depth discontinuity (another surface) fail the
gate, so steps stay where they are; pixels with no measurement stay without.

What it costs: along a crease (a box standing on the floor, where the depth is continuous)
the gate cannot tell the surfaces apart and blends them over half a window, which puts a
few points up to a few mm in front of the box's foot; larger windows make that worse, so
5 pixels it is (the bar test's volume ratio is best there).
"""

from __future__ import annotations

import numpy as np

from perception.depth_cloud import DEPTH_NOISE_K_PER_M, CameraIntrinsics, valid_depth_mask
from perception.exceptions import PerceptionError

#: Side of the averaging window [pixels], odd.
SMOOTHING_WINDOW_PX = 5
#: Fixed part of the range gate [m] (a surface tilted to the ray changes depth by up to a
#: few mm from pixel to pixel at 2 m).
SMOOTHING_GATE_M = 0.02
#: Noise sigmas added to the gate.
SMOOTHING_GATE_SIGMAS = 3.0


def smooth_depth(
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    window_px: int = SMOOTHING_WINDOW_PX,
    gate_m: float = SMOOTHING_GATE_M,
    gate_sigmas: float = SMOOTHING_GATE_SIGMAS,
    k_per_m: float = DEPTH_NOISE_K_PER_M,
) -> np.ndarray:
    """The depth image with each valid pixel replaced by the mean of its same-surface
    neighbours (see the module's text); invalid pixels read 0. # (H, W) [m]"""
    if isinstance(window_px, bool) or not isinstance(window_px, int) or window_px < 1 or (
        window_px % 2 == 0
    ):
        raise PerceptionError(f"window_px must be an odd integer >= 1, got {window_px!r}")
    if not gate_m >= 0.0 or not gate_sigmas >= 0.0:
        raise PerceptionError(
            f"gate_m and gate_sigmas must be >= 0, got {gate_m!r} and {gate_sigmas!r}"
        )
    depth = intrinsics.check_image(depth_m)
    valid = valid_depth_mask(depth, intrinsics)
    centre = np.where(valid, depth, 0.0).astype(np.float32)
    gate = (gate_m + gate_sigmas * k_per_m * centre * centre).astype(np.float32)
    smoothed = _gated_mean(_gated_mean(centre, centre, gate, window_px, 1), centre, gate,
                           window_px, 0)
    return np.where(valid, smoothed, 0.0).astype(float)


def _gated_mean(values, centre, gate, window_px: int, axis: int) -> np.ndarray:
    """Mean of ``values`` over a 1 x window_px line along ``axis`` (0 rows, 1 columns),
    counting only the entries whose original depth (``centre``) is within ``gate`` of the
    middle one's."""
    r = window_px // 2
    pad = [(0, 0), (0, 0)]
    pad[axis] = (r, r)
    padded_values = np.pad(values, pad)
    padded_depth = np.pad(centre, pad)
    total = np.zeros_like(values)
    count = np.zeros_like(values)
    n = values.shape[axis]
    for offset in range(window_px):
        index = slice(offset, offset + n)
        take = (index, slice(None)) if axis == 0 else (slice(None), index)
        depth = padded_depth[take]
        same = (depth > 0.0) & (np.abs(depth - centre) <= gate)
        total += np.where(same, padded_values[take], np.float32(0.0))
        count += same
    return total / np.maximum(count, np.float32(1.0))
