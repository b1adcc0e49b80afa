"""Commitment policy and exclusions of the A* footstep planner (:mod:`planner.astar_footsteps`).

A plan that reaches the goal is committed (:class:`CommittedPlan`); before every step
:func:`committed_remainder` tells whether its rest still holds from the current feet, and
:func:`search_limits` how much searching is then allowed (the module docstring of
:mod:`planner.astar_footsteps` tells the whole policy). Exclusions (footholds, or
transitions stance -> foothold, to avoid) are parsed by :func:`as_exclusion` and applied to
candidate steps by :func:`not_excluded`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.astar_config import AStarConfig
from planner.exceptions import PlanningError
from planner.footstep_plan import Foothold, wrap_angle
from scenes import Pose2D

#: A committed step: (foothold, dz [m], dy [m]).
CommittedStep = tuple[Foothold, float, float]
#: An exclusion: (stance or None for any, foothold).
Exclusion = tuple[Foothold | None, Foothold]


@dataclass(frozen=True)
class CommittedPlan:
    """The last plan that reached the goal: from ``stance`` (the swing foot lifting off at
    ``swing``), the steps (foothold, dz, dy) and the path cost ``g`` up to and including
    each step."""

    goal: Pose2D
    stance: Foothold
    swing: Foothold
    steps: tuple[CommittedStep, ...]
    g: tuple[float, ...]


def _pose_offset(a: Foothold, b: Foothold, tol_m: float, tol_rad: float) -> float:
    """How far apart two poses of the same foot are, in units of the tolerances (inf for
    different feet): max(distance / ``tol_m``, |yaw difference| / ``tol_rad``)."""
    if a.foot != b.foot:
        return math.inf
    return max(math.hypot(a.x - b.x, a.y - b.y) / tol_m, abs(wrap_angle(a.yaw - b.yaw)) / tol_rad)


def same_pose(a: Foothold, b: Foothold, tol_m: float, tol_rad: float) -> bool:
    """The same foot within ``tol_m`` [m] and ``tol_rad`` [rad]."""
    return _pose_offset(a, b, tol_m, tol_rad) <= 1.0


def as_exclusion(item) -> Exclusion:
    """An exclusion from a Foothold or a (stance, foothold) pair.

    Raises:
        PlanningError: ``item`` is neither.
    """
    if isinstance(item, Foothold):
        return None, item
    try:
        stance, foothold = item
    except (TypeError, ValueError) as err:
        raise PlanningError(
            f"an exclusion is a Foothold or a (stance, foothold) pair of Footholds, got {item!r}"
        ) from err
    if not (isinstance(stance, Foothold) and isinstance(foothold, Foothold)):
        raise PlanningError(
            f"an exclusion is a Foothold or a (stance, foothold) pair of Footholds, got {item!r}"
        )
    return stance, foothold


def not_excluded(
    exclusions: list[Exclusion], config: AStarConfig, foot, x, y, yaw, new_foot, cx, cy, cyaw
) -> np.ndarray:
    """(k,) bool: the steps from the stance (foot, x, y, yaw) to footholds of ``new_foot``
    at (cx, cy, cyaw) (k,) that no exclusion covers (within ``exclusion_tol_m`` /
    ``exclusion_tol_rad``)."""
    keep = np.ones(len(cx), dtype=bool)
    tol_m, tol_rad = config.exclusion_tol_m, config.exclusion_tol_rad
    for stance, foothold in exclusions:
        if foothold.foot != new_foot:
            continue
        if stance is not None and (
            stance.foot != foot
            or math.hypot(stance.x - x, stance.y - y) > tol_m
            or abs(wrap_angle(stance.yaw - yaw)) > tol_rad
        ):
            continue
        near = np.hypot(cx - foothold.x, cy - foothold.y) <= tol_m
        near &= np.abs((cyaw - foothold.yaw + math.pi) % (2 * math.pi) - math.pi) <= tol_rad
        keep &= ~near
    return keep


def _start_index(committed: CommittedPlan, stance: Foothold, swing: Foothold, cfg) -> int | None:
    """Index of the committed step whose stance foothold is the current stance foot (and
    whose lift-off the current swing foot), or None.

    Of the steps that match within the tolerances the closest one wins (the later on a
    tie): a short step (a 3 cm shuffle before a step over) leaves both the plan's start
    and its next foothold within ``commit_tol_m`` of the foot, and taking the first match
    sent the robot back to the start of its plan before every step, a loop in place."""
    seq = [committed.stance] + [f for f, _, _ in committed.steps]
    lifts = [committed.swing, committed.stance] + seq[1:-1]  # lift-off of step j - 1
    tol_m, tol_rad = cfg.commit_tol_m, cfg.commit_tol_rad
    best, best_offset = None, math.inf
    for j in range(1, len(seq)):
        # the stance foot on the step's stance foothold and the swing foot on its
        # lift-off (a plan may pass a pose twice, e.g. turning on the spot)
        if seq[j].foot != swing.foot:
            continue
        on_stance = _pose_offset(seq[j - 1], stance, tol_m, tol_rad)
        on_lift = _pose_offset(lifts[j - 1], swing, 2 * tol_m, 2 * tol_rad)
        if on_stance <= 1.0 and on_lift <= 1.0 and on_stance + on_lift <= best_offset:
            best, best_offset = j - 1, on_stance + on_lift
    return best


def committed_remainder(
    committed: CommittedPlan,
    goal: Pose2D,
    stance: Foothold,
    swing: Foothold,
    config: AStarConfig,
    transition_valid: Callable[..., bool],
) -> tuple[list[CommittedStep], float] | None:
    """The rest of the committed plan from the current feet and its cost, if it holds.

    It holds when the same goal is planned for, the current stance foot is (within
    ``commit_tol_m`` / ``commit_tol_rad``) one of its footholds followed by a step of the
    current swing foot, and every remaining step is still valid
    (``transition_valid(stance, lift, target, dz, dy, slack)``, with the current obstacles
    and exclusions; the first one from the real feet, with slack)."""
    if (committed.goal.x, committed.goal.y, committed.goal.yaw) != (goal.x, goal.y, goal.yaw):
        return None
    start = _start_index(committed, stance, swing, config)
    if start is None:
        return None
    rest = list(committed.steps[start:])
    here, lift = stance, swing
    for k, (f, dz, dy) in enumerate(rest):
        # the first step starts from the real feet, up to the tolerance off the plan: its
        # reach may exceed the limits by as much (the gap and obstacle checks stay)
        if not transition_valid(here, lift, f, dz, dy, slack=k == 0):
            return None
        here, lift = f, here
    before = committed.g[start - 1] if start > 0 else 0.0
    return rest, committed.g[-1] - before


def search_limits(kept: list[CommittedStep] | None, config: AStarConfig) -> tuple:
    """(expansion cap, expansion budget) of the search, each None for the default: while
    the committed rest ``kept`` holds, near the goal (at most ``committed_search_steps``
    left, where a few expansions reach it) a short search may still find a better plan
    from the real feet (cap ``committed_search_expansions``), farther none (cap 0); when
    it no longer holds, a plan from scratch with the first plan's expansions (the time
    limit stays the replanning one)."""
    if kept is None:
        return None, config.first_plan_expansions
    near = len(kept) <= config.committed_search_steps
    return (config.committed_search_expansions if near else 0), None


__all__ = [
    "CommittedPlan",
    "CommittedStep",
    "Exclusion",
    "as_exclusion",
    "committed_remainder",
    "not_excluded",
    "same_pose",
    "search_limits",
]
