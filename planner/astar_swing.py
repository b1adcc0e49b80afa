"""Swing geometry of the A* footstep planner (:mod:`planner.astar_footsteps`).

A step's swing is checked at the planner's samples of the unit swing
(:func:`planner.step_over.swing_samples`: ``line`` along the step, ``vertical`` per unit
dz, ``sagittal`` per unit dy, each (n,)): the swept sole keeps the gap to the stance sole
(:func:`swing_clears_stance`), the swept foot and lower leg miss the obstacles
(:func:`swing_hits`), and where only low obstacles are met the swing is raised over them
(:func:`raise_swings`, :func:`planner.step_over.design_step_over_batch`). The upper body
over the point between the feet stays clear of tall obstacles (:func:`upper_body_clear`).
A raised swing travels on its foothold as :class:`~planner.swing_parameters.SwingParameters`
(:func:`step_foothold`).

Arrays (k,) are k candidate steps; positions are world [m], yaws [rad].
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from planner.foothold_validity import SWING_FOOT_GAP_M, ObstacleMap, soles_apart
from planner.footstep_plan import Foothold
from planner.step_over import design_step_over_batch, swing_samples
from planner.swing_parameters import SwingParameters, is_raised


class SwingSamples(NamedTuple):
    """The unit swing at the planner's sample times, each (n,): position along the step
    per unit length, height per unit dz, sagittal offset per unit dy."""

    line: np.ndarray
    vertical: np.ndarray
    sagittal: np.ndarray

    @classmethod
    def at(cls, n: int) -> SwingSamples:
        """The profiles at ``n`` interior unit-swing times."""
        return cls(*swing_samples(n))


def step_foothold(foot: str, x: float, y: float, z: float, yaw: float, dz_m, dy_m) -> Foothold:
    """The foothold of a planned step; a raised swing (dz [m], dy [m]) rides on it as its
    ``swing`` and makes it a ``step_over``."""
    if is_raised(dz_m, dy_m):
        return Foothold(foot, x, y, z, yaw, SwingParameters(dz_m, dy_m))
    return Foothold(foot, x, y, z, yaw)


def upper_body_clear(
    obstacle_map: ObstacleMap, x: float, y: float, cx: np.ndarray, cy: np.ndarray
) -> np.ndarray:
    """(k,) bool: the upper body clear of tall obstacles during the step from the stance
    foot at (x, y) to footholds (cx, cy) (k,): over the point between the feet and where
    it sways to in single support, halfway from there to the stance foot (the CoM's
    lateral swing is about a quarter of the step width)."""
    mx, my = 0.5 * (x + cx), 0.5 * (y + cy)
    k = len(mx)
    ok = obstacle_map.upper_body_free(
        np.concatenate([mx, 0.5 * (mx + x)]), np.concatenate([my, 0.5 * (my + y)])
    )
    return ok[:k] & ok[k:]


def swing_clears_stance(
    line: np.ndarray, lift: Foothold, cx, cy, cyaw, stance: tuple[float, float, float]
) -> np.ndarray:
    """(k,) bool: the nominal swing sole from ``lift`` to (cx, cy, cyaw) (k,), sampled at
    ``line``, keeps :data:`~planner.foothold_validity.SWING_FOOT_GAP_M` from the stance
    sole (sole frame ``stance`` = (x, y, yaw))."""
    if len(cx) == 0:
        return np.zeros(0, dtype=bool)
    line = line[None, :]
    dyaw = (cyaw - lift.yaw + math.pi) % (2.0 * math.pi) - math.pi
    sx = lift.x + line * (cx - lift.x)[:, None]
    sy = lift.y + line * (cy - lift.y)[:, None]
    syaw = lift.yaw + line * dyaw[:, None]
    apart = soles_apart(sx.ravel(), sy.ravel(), syaw.ravel(), stance, SWING_FOOT_GAP_M)
    return apart.reshape(len(cx), -1).all(axis=1)


def swing_hits(
    obstacle_map: ObstacleMap, samples: SwingSamples, lx, ly, lyaw, ex, ey, dyaw, dz, dy
) -> np.ndarray:
    """(k, n_shapes) bool: obstacles met by the swings from the lift-off (lx, ly, lyaw)
    by (ex, ey, dyaw) (k,) with offsets dz, dy (k,) [m]."""
    length = np.hypot(ex, ey)
    moves = length > 1e-9
    safe = np.maximum(length, 1e-9)
    ux = np.where(moves, ex / safe, 0.0)
    uy = np.where(moves, ey / safe, 0.0)
    line = samples.line[None, :]
    sag = samples.sagittal[None, :] * dy[:, None]
    sx = lx + line * ex[:, None] + sag * ux[:, None]
    sy = ly + line * ey[:, None] + sag * uy[:, None]
    syaw = (lyaw + line * dyaw[:, None]).ravel()
    sz = samples.vertical[None, :] * dz[:, None]
    hits = obstacle_map.swing_collisions_trig(
        sx.ravel(), sy.ravel(), syaw, sz.ravel(), np.cos(syaw), np.sin(syaw)
    )
    return hits.reshape(len(ex), samples.line.size, -1).any(axis=1)


def raise_swings(
    obstacle_map: ObstacleMap, lx: float, ly: float, ex, ey, hits
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Raised swings (ok, dz [m], dy [m]), each (k,), over the obstacles ``hits``
    (k, n_shapes) of the straight steps from (lx, ly) by (ex, ey) (k,)."""
    length = np.hypot(ex, ey)
    ux, uy = ex / np.maximum(length, 1e-9), ey / np.maximum(length, 1e-9)
    used = np.flatnonzero(hits.any(axis=0))
    k = len(ex)
    start = np.zeros((k, len(used)))
    end = np.zeros((k, len(used)))
    top = np.zeros((k, len(used)))
    for col, j in enumerate(used):
        shape = obstacle_map.shapes[j]
        proj = ux[:, None] * shape.vertices[None, :, 0] + uy[:, None] * shape.vertices[None, :, 1]
        base = ux * lx + uy * ly
        start[:, col] = proj.min(axis=1) - base - shape.radius
        end[:, col] = proj.max(axis=1) - base + shape.radius
        top[:, col] = shape.z_high
    ok, dz, dy = design_step_over_batch(length, start, end, top, hits[:, used])
    ok &= length > 1e-6
    return ok, dz, dy


__all__ = [
    "SwingSamples",
    "is_raised",
    "raise_swings",
    "step_foothold",
    "swing_clears_stance",
    "swing_hits",
    "upper_body_clear",
]
