"""The progress monitor: steps from partial footstep plans that bring the feet no closer
to the goal end the episode as unreachable; detours of a plan to the goal do not."""

from planner.footstep_plan import Foothold
from scenes import Pose2D
from sim.progress import (
    NO_PROGRESS,
    NO_PROGRESS_STEPS,
    NO_PROGRESS_STEPS_FULL,
    SEARCH_LIMIT,
    ProgressMonitor,
)

GOAL = Pose2D(3.0, 0.0, 0.0)


def feet(x: float) -> dict:
    return {
        "left": Foothold("left", x, 0.1, 0.0, 0.0),
        "right": Foothold("right", x, -0.1, 0.0, 0.0),
    }


def test_shuffling_on_partial_plans_stalls():
    m = ProgressMonitor()
    m.planned("limit")
    assert not m.stalled(feet(1.0), GOAL, False)  # the first step sets the best
    results = []
    for _ in range(NO_PROGRESS_STEPS):
        m.planned("limit")
        results.append(m.stalled(feet(1.01), GOAL, False))
    assert results == [False] * (NO_PROGRESS_STEPS - 1) + [True]


def test_a_detour_of_a_full_plan_is_progress_for_a_while():
    m = ProgressMonitor()
    out = []
    for k in range(NO_PROGRESS_STEPS_FULL + 1):  # walking away around an obstacle
        m.planned("horizon")  # a plan that reaches the goal, cut to the horizon
        out.append(m.stalled(feet(1.0 - 0.05 * k), GOAL, False))
    # longer than NO_PROGRESS_STEPS, but stepping in place for good is stopped too
    assert out == [False] * NO_PROGRESS_STEPS_FULL + [True]


def test_progress_a_new_goal_and_moving_obstacles_reset_or_hold():
    m = ProgressMonitor()
    m.planned("limit")
    for k in range(10):  # 0.1 m closer every step: progress
        assert not m.stalled(feet(1.0 + 0.1 * k), GOAL, False)
    m = ProgressMonitor()
    for _ in range(NO_PROGRESS_STEPS):
        m.planned("limit")
        m.stalled(feet(1.0), GOAL, False)
    assert not m.stalled(feet(1.0), Pose2D(1.0, 2.0, 0.0), False)  # a new goal
    m.planned("limit")
    for _ in range(NO_PROGRESS_STEPS + 2):
        assert not m.stalled(feet(1.0), Pose2D(1.0, 2.0, 0.0), True)  # the way may open


def test_the_first_stall_searches_on_and_a_second_one_says_why():
    m = ProgressMonitor()
    m.planned("limit")
    m.stalled(feet(1.0), GOAL, False)
    for _ in range(NO_PROGRESS_STEPS - 1):
        m.stalled(feet(1.0), GOAL, False)
    assert m.stalled(feet(1.0), GOAL, False) and not m.searched_on
    m.searching_on()  # the episode stands and searches on from the stance: a new window
    assert m.searched_on
    out = [m.stalled(feet(1.0), GOAL, False) for _ in range(NO_PROGRESS_STEPS)]
    assert out == [False] * (NO_PROGRESS_STEPS - 1) + [True]
    assert m.stop_reason() == SEARCH_LIMIT  # its plans were still partial: it ran out
    m.planned("horizon")
    assert m.stop_reason() == NO_PROGRESS  # plans to the goal that make no way
    # progress again: a later stall may search on once more
    assert not m.stalled(feet(1.5), GOAL, False)
    assert not m.searched_on
