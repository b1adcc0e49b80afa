"""The edge-preserving smoothing divides the noise and keeps depth steps sharp."""

from __future__ import annotations

import numpy as np
import pytest

from perception.depth_cloud import DEPTH_NOISE_K_PER_M, XTION, noisy_depth
from perception.depth_smoothing import smooth_depth
from perception.exceptions import PerceptionError


def _step_image() -> np.ndarray:
    depth = np.full((XTION.height_px, XTION.width_px), 2.0)
    depth[:, 320:] = 2.5  # a 50 cm step
    depth[:20] = 0.0  # no measurement
    return depth


def test_noise_is_divided_and_the_step_stays():
    true = _step_image()
    noisy = noisy_depth(true, XTION, np.random.default_rng(4), edge_dropout=0.0)
    smoothed = smooth_depth(noisy, XTION)
    flat = (slice(50, 450), slice(20, 300))
    sigma = DEPTH_NOISE_K_PER_M * 4.0
    assert np.std(noisy[flat] - 2.0) == pytest.approx(sigma, rel=0.05)
    # A 5 x 5 window (two passes of 5) averages 25 pixels: sigma / 5 (here within 20 %).
    assert np.std(smoothed[flat] - 2.0) < 0.24 * sigma
    # Beside the step every pixel keeps its own side's depth: no blend across it.
    left, right = smoothed[50:450, 315:320], smoothed[50:450, 320:325]
    assert np.abs(left - 2.0).max() < 4.0 * sigma
    assert np.abs(right - 2.5).max() < 4.0 * DEPTH_NOISE_K_PER_M * 6.25
    assert (smoothed[:20] == 0.0).all() and (smoothed[20:] > 0.0).all()


def test_window_must_be_odd():
    with pytest.raises(PerceptionError, match="odd integer"):
        smooth_depth(_step_image(), XTION, window_px=4)
