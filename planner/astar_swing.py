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

from planner.foothold_validity import (
    SWING_FOOT_GAP_M,
    UPPER_BODY_RADIUS_M,
    ObstacleMap,
    soles_apart,
)
from planner.footstep_plan import Foothold
from planner.step_over import SOLE_MARGIN_M, swing_samples
from planner.step_over_kernel import design_arrays, raised_swings
from planner.swing_parameters import SwingParameters, is_raised
from robot.model import SOLE_HALF_WIDTH_M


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
    obstacle_map: ObstacleMap,
    x: float,
    y: float,
    cx: np.ndarray,
    cy: np.ndarray,
    lift: tuple[float, float] | None = None,
) -> np.ndarray:
    """(k,) bool: the upper body clear of tall obstacles during the step from the stance
    foot at (x, y) to footholds (cx, cy) (k,): over the point between the feet and where
    it sways to in single support, halfway from there to the stance foot (the CoM's
    lateral swing is about a quarter of the step width).

    With the swing foot's lift-off ``lift`` (x, y) (the search's escape from where the
    robot stands, `planner.astar_search.Search`): a robot that already stands closer than
    `UPPER_BODY_RADIUS_M` may take any step that brings it no closer than it is now."""
    mx, my = 0.5 * (x + cx), 0.5 * (y + cy)
    k = len(mx)
    px, py = np.concatenate([mx, 0.5 * (mx + x)]), np.concatenate([my, 0.5 * (my + y)])
    if lift is None:
        ok = obstacle_map.upper_body_free(px, py)
        return ok[:k] & ok[k:]
    need = upper_body_need(obstacle_map, x, y, lift)
    dist = obstacle_map.upper_body_distance(px, py)
    return (dist[:k] >= need) & (dist[k:] >= need)


def upper_body_need(obstacle_map: ObstacleMap, x: float, y: float, lift) -> float:
    """The distance [m] from tall obstacles that a step from the stance foot at (x, y) must
    keep the upper body at: `UPPER_BODY_RADIUS_M`, or with the swing foot's lift-off
    ``lift`` (x, y) (the escape of :func:`upper_body_clear`) no less than it has now."""
    if lift is None:
        return UPPER_BODY_RADIUS_M
    m0x, m0y = 0.5 * (x + lift[0]), 0.5 * (y + lift[1])
    now = obstacle_map.upper_body_distance(
        np.array([m0x, 0.5 * (m0x + x)]), np.array([m0y, 0.5 * (m0y + y)])
    )
    return min(UPPER_BODY_RADIUS_M, float(now.min()))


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


#: Half-width of the strip along a straight swing that the foot sweeps [m]: the sole's
#: half-width and its margin.
STRIP_HALF_WIDTH_M = SOLE_HALF_WIDTH_M + SOLE_MARGIN_M


def strip_interval(
    vertices: np.ndarray, radius_m: float, lx: float, ly: float, ux, uy, half_width_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """The extent along each swing direction (ux, uy) (k,) from (lx, ly) [m] of the part of a
    convex footprint (its vertices (m, 2), swept by ``radius_m``) that lies within
    ``half_width_m`` of the swing's line: (start, end) (k,) [m]. Only that part is what the
    foot passes over: the whole footprint's projection made a 10 m bar crossed 2 degrees
    off square 0.35 m deep. A direction whose strip misses the footprint gets the whole
    projection (the caller's swing samples said it hits). The readable formulation of what
    :func:`raise_swings` computes compiled (a test holds the two equal)."""
    vx, vy = vertices[None, :, 0] - lx, vertices[None, :, 1] - ly  # (1, m)
    ux, uy = np.asarray(ux, float)[:, None], np.asarray(uy, float)[:, None]
    du = ux * vx + uy * vy  # (k, m) along the swing
    dn = -uy * vx + ux * vy  # (k, m) across it
    w = half_width_m + radius_m
    cand = [np.where(np.abs(dn) <= w, du, np.nan)]  # vertices inside the strip
    m = vertices.shape[0]
    edges = [(i, (i + 1) % m) for i in range(m if m > 2 else m - 1)]
    for i, j in edges:  # where the edges cross the strip's two borders
        den = dn[:, j] - dn[:, i]
        safe = np.where(np.abs(den) > 1e-12, den, 1.0)
        for border in (-w, w):
            t = (border - dn[:, i]) / safe
            ok = (np.abs(den) > 1e-12) & (t >= 0.0) & (t <= 1.0)
            cand.append(np.where(ok, du[:, i] + t * (du[:, j] - du[:, i]), np.nan)[:, None])
    pts = np.concatenate(cand, axis=1)
    seen = np.isfinite(pts).any(axis=1)
    lo = np.where(seen, np.nanmin(np.where(np.isfinite(pts), pts, np.inf), axis=1), du.min(axis=1))
    hi = np.where(seen, np.nanmax(np.where(np.isfinite(pts), pts, -np.inf), axis=1), du.max(axis=1))
    return lo - radius_m, hi + radius_m


#: Largest angle [rad] between a step over an elongated obstacle (a bar, a pipe) and its
#: shortest way across (`planner.sole_geometry.ObstacleShape.crossing_normal`). The
#: step-over design reasons in the step's sagittal plane (`planner.step_over`); crossed
#: obliquely, the obstacle is deeper by 1/cos of the angle and its near edge runs at a slant
#: under the trailing toe, and with the depth read along the foot's strip (`strip_interval`)
#: the search took crossings of 28-61 degrees on generated courses, 4 of which fell in
#: MuJoCo (the whole-footprint depth had kept crossings within 16 degrees). jrl-walkgen's
#: HRP-2 step-over likewise crosses square to the obstacle. 20 degrees deepens a bar by 6 %.
MAX_CROSSING_ANGLE_RAD = math.radians(20.0)
#: A footprint at least this many times as long as it is wide is elongated (a bar, a pipe):
#: only those have one way across; a post or a square block is crossed from any side.
ELONGATED_RATIO = 2.0
COS_MAX_CROSSING = math.cos(MAX_CROSSING_ANGLE_RAD)
_DESIGN = design_arrays()  # the compiled design's profiles and constants


def raise_swings(
    obstacle_map: ObstacleMap, lx: float, ly: float, ex, ey, hits
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Raised swings (ok, dz [m], dy [m]), each (k,), over the obstacles ``hits``
    (k, n_shapes) of the straight steps from (lx, ly) by (ex, ey) (k,): each obstacle's
    extent along the foot's strip (:func:`strip_interval`), square crossings of elongated
    ones, and :func:`planner.step_over.design_step_over_batch`'s dz and dy, in one compiled
    loop (:func:`planner.step_over_kernel.raised_swings`, the same arithmetic)."""
    return raised_swings(
        float(lx), float(ly), np.asarray(ex, dtype=float), np.asarray(ey, dtype=float), hits,
        obstacle_map.packed_shapes, ELONGATED_RATIO, STRIP_HALF_WIDTH_M, COS_MAX_CROSSING,
        _DESIGN,
    )  # fmt: skip


def shortest_step_overs(valid: np.ndarray, only_over: np.ndarray, fwd: np.ndarray) -> np.ndarray:
    """``valid`` (k,) with only the shortest (``fwd`` [m]) of the valid step-over actions
    (``only_over``) kept. A step-over step is as long as its obstacle needs: longer ones
    only lengthen the double support the hip must travel (the stance ankle then bends past
    its range), and they let the search trade a long step over an obstacle's end for the
    steps around it."""
    over = np.flatnonzero(valid & only_over)
    if over.size <= 1:
        return valid
    out = valid.copy()
    out[over[fwd[over] > fwd[over].min() + 1e-9]] = False
    return out


__all__ = [
    "SwingSamples",
    "is_raised",
    "raise_swings",
    "shortest_step_overs",
    "step_foothold",
    "swing_clears_stance",
    "swing_hits",
    "upper_body_clear",
    "upper_body_need",
]
