"""Footstep plans: reachability, the free-space generator and explicit footsteps."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from planner.explicit_footsteps import ExplicitFootsteps
from planner.footstep_generator import FreeSpaceFootsteps
from planner.footstep_plan import (
    Foothold,
    FootstepLimits,
    FootstepPlan,
    foothold_at,
    goal_reached,
    other_foot,
    stance_midpoint,
    step_in_stance_frame,
    step_is_reachable,
    wrap_angle,
)
from planner.swing_parameters import SwingParameters
from scenes import Footstep, Pose2D

LIMITS = FootstepLimits()
WIDTH = LIMITS.nominal_width_m
STEP_BUDGET = 80


def standing(pose: Pose2D, swing: str = "left") -> tuple[Foothold, Foothold]:
    """(stance, swing) of a robot standing with parallel feet about ``pose``."""
    return foothold_at(pose, other_foot(swing), WIDTH), foothold_at(pose, swing, WIDTH)


def check_steps(stance: Foothold, swing: Foothold, plan: FootstepPlan) -> None:
    """Every step reachable from the foot before it, feet alternating and never crossed."""
    previous = stance
    expected = swing.foot
    for i, foothold in enumerate(plan.footholds):
        assert foothold.foot == expected, f"step {i}: {foothold.foot} after {previous.foot}"
        ok, reason = step_is_reachable(previous, foothold, LIMITS)
        assert ok, f"step {i} unreachable: {reason} ({previous} -> {foothold})"
        # Not crossed in either foot's frame: the left foot is to the left of the right one.
        for a, b in ((previous, foothold), (foothold, previous)):
            _, left, _ = step_in_stance_frame(a, b)
            side = 1.0 if b.foot == "left" else -1.0
            assert side * left > 0.0, f"step {i}: feet crossed"
        previous = foothold
        expected = other_foot(expected)


def assert_closed_at(
    stance: Foothold, plan: FootstepPlan, goal: Pose2D, tol_m: float = 1e-6
) -> None:
    """The feet after the plan (its last two footholds, or the stance and the only one)
    stand parallel at nominal width about ``goal``."""
    assert plan.reached_goal and plan.reason == "goal"
    assert plan.footholds
    a, b = (stance, *plan.footholds)[-2:]
    for foothold in (a, b):
        expected = foothold_at(goal, foothold.foot, WIDTH)
        assert math.hypot(foothold.x - expected.x, foothold.y - expected.y) <= tol_m
        assert abs(wrap_angle(foothold.yaw - goal.yaw)) <= 1e-6
    assert goal_reached(a, b, goal, tol_m=0.15, tol_rad=0.2)


def final_feet(stance: Foothold, swing: Foothold, plan: FootstepPlan) -> tuple[Foothold, ...]:
    return (swing, stance, *plan.footholds)[-2:]


# --------------------------------------------------------------------------------------
# footstep_plan


def test_step_is_reachable_accepts_a_nominal_step() -> None:
    right = foothold_at(Pose2D(0.0, 0.0, 0.0), "right", WIDTH)
    left = foothold_at(Pose2D(0.3, 0.0, 0.0), "left", WIDTH)
    assert step_is_reachable(right, left, LIMITS) == (True, "ok")


@pytest.mark.parametrize(
    ("x", "y", "yaw", "word"),
    [
        (0.0, -0.05, 0.0, "crosses"),  # left foot to the right of the right foot
        (0.0, 0.10, 0.0, "narrow"),
        (0.0, 0.40, 0.0, "wide"),
        (0.31, 0.19, 0.0, "too long"),
        (-0.11, 0.19, 0.0, "back"),
        (0.0, 0.19, 0.36, "outward"),  # left foot turned left: outward
        (0.0, 0.19, -0.11, "inward"),
    ],
)
def test_step_is_reachable_rejects(x: float, y: float, yaw: float, word: str) -> None:
    right = Foothold("right", 1.0, 2.0, 0.0, 0.5)
    # The left foothold given in the right foot's sole frame, rotated into the world.
    c, s = math.cos(0.5), math.sin(0.5)
    left = Foothold("left", 1.0 + c * x - s * y, 2.0 + s * x + c * y, 0.0, 0.5 + yaw)
    ok, reason = step_is_reachable(right, left, LIMITS)
    assert not ok
    assert word in reason


def test_step_is_reachable_mirrors_for_the_right_foot() -> None:
    left = Foothold("left", 0.0, 0.0, 0.0, 0.0)
    assert step_is_reachable(left, Foothold("right", 0.2, -0.19, 0.0, -0.3), LIMITS)[0]
    assert not step_is_reachable(left, Foothold("right", 0.2, -0.19, 0.0, 0.2), LIMITS)[0]
    assert not step_is_reachable(left, Foothold("right", 0.2, 0.05, 0.0, 0.0), LIMITS)[0]
    assert not step_is_reachable(left, Foothold("left", 0.2, 0.0, 0.0, 0.0), LIMITS)[0]


def test_limits_are_validated() -> None:
    with pytest.raises(ValueError, match="min_width_m <= nominal_width_m"):
        FootstepLimits(nominal_width_m=0.1)
    with pytest.raises(ValueError, match="max_step_length_m"):
        FootstepLimits(max_step_length_m=0.0)
    with pytest.raises(ValueError, match="max_turn_rad"):
        dataclasses.replace(LIMITS, max_turn_rad=-0.1)


def test_stance_midpoint_averages_angles_across_pi() -> None:
    a = Foothold("left", 0.0, 0.1, 0.0, math.pi - 0.1)
    b = Foothold("right", 1.0, -0.1, 0.0, -math.pi + 0.1)
    mid = stance_midpoint(a, b)
    assert (mid.x, mid.y) == pytest.approx((0.5, 0.0))
    assert abs(wrap_angle(mid.yaw - math.pi)) < 1e-12
    assert goal_reached(a, b, Pose2D(0.5, 0.1, -math.pi + 0.15))
    assert not goal_reached(a, b, Pose2D(0.5, 0.2, math.pi))


# --------------------------------------------------------------------------------------
# FreeSpaceFootsteps


def test_flat_straight_has_equal_steps_within_max_length() -> None:
    goal = Pose2D(4.0, 0.0, 0.0)
    stance, swing = standing(Pose2D(0.0, 0.0, 0.0))
    plan = FreeSpaceFootsteps().plan(stance, swing, goal, max_steps=100)
    check_steps(stance, swing, plan)
    lengths = [
        step_in_stance_frame(a, b)[0]
        for a, b in zip((stance, *plan.footholds), plan.footholds, strict=False)
    ]
    assert all(dl <= LIMITS.max_step_length_m + 1e-9 for dl in lengths)
    assert 14 <= len(plan.footholds) <= 15
    assert np.allclose(lengths[:-1], 4.0 / 14.0)  # equal steps, then the closing step
    assert lengths[-1] == pytest.approx(0.0)
    assert_closed_at(stance, plan, goal, tol_m=0.01)


@pytest.mark.parametrize("swing_foot", ["left", "right"])
@pytest.mark.parametrize(
    "goal",
    [Pose2D(2.0, 1.0, math.pi / 2), Pose2D(0.0, 0.0, math.pi), Pose2D(0.0, 0.0, -math.pi)],
    ids=["curve", "turn_180", "turn_minus_180"],
)
def test_curve_and_turn_on_the_spot(goal: Pose2D, swing_foot: str) -> None:
    stance, swing = standing(Pose2D(0.0, 0.0, 0.0), swing_foot)
    plan = FreeSpaceFootsteps().plan(stance, swing, goal, max_steps=STEP_BUDGET)
    check_steps(stance, swing, plan)
    assert_closed_at(stance, plan, goal)
    assert goal_reached(*final_feet(stance, swing, plan), goal, tol_m=0.15, tol_rad=0.2)
    if goal.x == 0.0:  # on the spot: the midpoint stays put, the turn is fast
        for a, b in zip(plan.footholds, plan.footholds[1:], strict=False):
            mid = stance_midpoint(a, b)
            assert math.hypot(mid.x, mid.y) < 0.05
        assert len(plan.footholds) <= 16


def test_horizon_and_already_at_goal() -> None:
    planner = FreeSpaceFootsteps()
    goal = Pose2D(4.0, 0.0, 0.0)
    stance, swing = standing(Pose2D(0.0, 0.0, 0.0))
    full = planner.plan(stance, swing, goal, max_steps=100)
    cut = planner.plan(stance, swing, goal, max_steps=5)
    # the cut plan still counts the steps to the goal beyond its horizon
    assert full.reached_goal and full.steps_to_goal == len(full.footholds)
    assert cut == FootstepPlan(full.footholds[:5], False, "horizon", len(full.footholds))
    none = planner.plan(stance, swing, goal, max_steps=0)
    assert none.reason == "horizon" and none.steps_to_goal == len(full.footholds)
    at_goal = standing(goal)
    assert planner.plan(*at_goal, goal, max_steps=10) == FootstepPlan((), True, "goal", 0)
    with pytest.raises(ValueError, match="max_steps"):
        planner.plan(stance, swing, goal, max_steps=-1)
    with pytest.raises(ValueError, match="both the left foot"):
        planner.plan(swing, swing, goal, max_steps=3)


def test_feet_apart_at_the_goal_are_closed() -> None:
    # Mid-turn the midpoint is within goal_reached's tolerance but the feet are not side by
    # side: the plan closes them instead of stopping.
    goal = Pose2D(0.0, 0.0, 0.0)
    stance = foothold_at(goal, "right", WIDTH)
    swing = foothold_at(Pose2D(0.0, 0.0, 0.3), "left", WIDTH)
    assert goal_reached(stance, swing, goal)
    plan = FreeSpaceFootsteps().plan(stance, swing, goal, max_steps=10)
    check_steps(stance, swing, plan)
    assert len(plan.footholds) == 1
    assert_closed_at(stance, plan, goal)


def test_footholds_take_the_stance_height_and_default_clearance() -> None:
    stance, swing = standing(Pose2D(0.0, 0.0, 0.0))
    stance = dataclasses.replace(stance, z=0.05)
    plan = FreeSpaceFootsteps().plan(stance, swing, Pose2D(1.0, 0.5, 0.3), max_steps=80)
    assert plan.reached_goal
    assert {(f.z, f.swing) for f in plan.footholds} == {(0.05, None)}


def test_same_input_same_plan() -> None:
    stance, swing = standing(Pose2D(0.3, -0.2, 1.0))
    goal = Pose2D(-2.0, 1.5, -2.0)
    planner = FreeSpaceFootsteps()
    assert planner.plan(stance, swing, goal, 80) == planner.plan(stance, swing, goal, 80)


def _random_case(rng: np.random.Generator) -> tuple[Foothold, Foothold, Pose2D]:
    start = Pose2D(*rng.uniform(-2.0, 2.0, size=2), rng.uniform(-math.pi, math.pi))
    radius, bearing = 5.0 * math.sqrt(rng.uniform()), rng.uniform(-math.pi, math.pi)
    goal = Pose2D(
        start.x + radius * math.cos(bearing),
        start.y + radius * math.sin(bearing),
        rng.uniform(-math.pi, math.pi),
    )
    stance, swing = standing(start, str(rng.choice(["left", "right"])))
    if rng.uniform() < 0.5:
        # Mid-stride: the stance foot was just placed by a random reachable step from the
        # swing foot (ahead or back, wide or narrow, turned).
        side = 1.0 if stance.foot == "left" else -1.0
        forward = rng.uniform(-LIMITS.max_backward_m, LIMITS.max_step_length_m)
        lateral = rng.uniform(LIMITS.min_width_m, LIMITS.max_width_m)
        turn = side * rng.uniform(-LIMITS.max_inward_turn_rad, LIMITS.max_turn_rad)
        c, s = math.cos(swing.yaw), math.sin(swing.yaw)
        stance = Foothold(
            stance.foot,
            swing.x + c * forward - s * side * lateral,
            swing.y + s * forward + c * side * lateral,
            0.0,
            wrap_angle(swing.yaw + turn),
        )
        assert step_is_reachable(swing, stance, LIMITS)[0]
    return stance, swing, goal


def test_random_goals_are_reached_by_reachable_steps_and_replanning() -> None:
    rng = np.random.default_rng(20160516)
    planner = FreeSpaceFootsteps()
    for case in range(250):
        stance, swing, goal = _random_case(rng)
        plan = planner.plan(stance, swing, goal, max_steps=STEP_BUDGET)
        context = f"case {case}: {stance} {swing} -> {goal}: {len(plan.footholds)} steps"
        assert plan.reached_goal, context
        check_steps(stance, swing, plan)
        assert_closed_at(stance, plan, goal)
        # Replan from the middle of the plan: the feet after step k.
        k = int(rng.integers(0, len(plan.footholds)))
        feet = (swing, stance, *plan.footholds[: k + 1])
        mid_stance, mid_swing = feet[-1], feet[-2]
        replan = planner.plan(mid_stance, mid_swing, goal, max_steps=STEP_BUDGET)
        assert replan.reached_goal, f"{context}; replanned after step {k}"
        check_steps(mid_stance, mid_swing, replan)
        if replan.footholds:
            assert_closed_at(mid_stance, replan, goal)
        assert len(replan.footholds) <= len(plan.footholds) - k + 2, context


def test_replanning_before_every_step_reaches_the_goal() -> None:
    # The controller's loop: plan, execute the first foothold, plan again from the new feet.
    rng = np.random.default_rng(7)
    planner = FreeSpaceFootsteps()
    for case in range(60):
        stance, swing, goal = _random_case(rng)
        for _ in range(STEP_BUDGET):
            plan = planner.plan(stance, swing, goal, max_steps=1)
            if not plan.footholds:
                break
            check_steps(stance, swing, plan)
            stance, swing = plan.footholds[0], stance
        else:
            pytest.fail(f"case {case}: goal {goal} not reached in {STEP_BUDGET} steps")
        assert plan.reached_goal
        assert goal_reached(stance, swing, goal, tol_m=0.02, tol_rad=0.05)


# --------------------------------------------------------------------------------------
# ExplicitFootsteps


def _explicit() -> list[Footstep]:
    return [
        Footstep("left", Pose2D(0.3, 0.095, 0.0), 0.05),
        Footstep("right", Pose2D(0.6, -0.095, 0.0)),
        Footstep("left", Pose2D(0.6, 0.095, 0.0)),
    ]


def test_explicit_footsteps_are_consumed_in_order() -> None:
    steps = _explicit()
    planner = ExplicitFootsteps(steps, floor_z=0.02)
    stance, swing = standing(Pose2D(0.0, 0.0, 0.0))
    goal = Pose2D(0.6, 0.0, 0.0)

    plan = planner.plan(stance, swing, goal, max_steps=10)
    assert [(f.foot, f.x, f.y, f.z, f.swing, f.step_over) for f in plan.footholds] == [
        ("left", 0.3, 0.095, 0.02, SwingParameters(dz_m=0.05), True),
        ("right", 0.6, -0.095, 0.02, None, False),
        ("left", 0.6, 0.095, 0.02, None, False),
    ]
    assert (plan.reached_goal, plan.reason, plan.steps_to_goal) == (True, "goal", 3)
    assert planner.plan(stance, swing, goal, max_steps=1) == FootstepPlan(
        plan.footholds[:1], False, "horizon", 3
    )
    short = planner.plan(stance, swing, Pose2D(3.0, 0.0, 0.0), 10)
    assert (short.reason, short.steps_to_goal) == ("end_of_footsteps", None)

    for k in range(1, 4):
        planner.consume()
        stance, swing = plan.footholds[k - 1], stance
        remaining = planner.plan(stance, swing, goal, max_steps=10)
        assert remaining.footholds == plan.footholds[k:]
        assert remaining.reached_goal
    with pytest.raises(ValueError, match="consume"):
        planner.consume()


def test_explicit_footsteps_reject_bad_lists() -> None:
    steps = _explicit()
    with pytest.raises(ValueError, match=r"footsteps\[2\] uses the right foot"):
        ExplicitFootsteps([steps[0], steps[1], steps[1]])
    stance, swing = standing(Pose2D(0.0, 0.0, 0.0), swing="right")
    with pytest.raises(ValueError, match=r"footsteps\[0\] is for the left foot.*swing foot"):
        ExplicitFootsteps(steps).plan(stance, swing, Pose2D(0.6, 0.0, 0.0), 10)
    planner = ExplicitFootsteps(steps)
    stance, swing = standing(Pose2D(0.0, 0.0, 0.0), swing="left")
    planner.plan(stance, swing, Pose2D(0.6, 0.0, 0.0), 10)
    # The left step was executed but consume() was forgotten.
    with pytest.raises(ValueError, match=r"footsteps\[0\].*consume\(\)"):
        planner.plan(planner.footholds[0], stance, Pose2D(0.6, 0.0, 0.0), 10)
