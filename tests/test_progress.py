"""The progress monitor: steps from partial footstep plans that bring the feet no closer
to the goal end the episode as unreachable; detours of a plan to the goal do not."""

from planner.footstep_plan import Foothold
from scenes import Pose2D
from sim.progress import NO_PROGRESS_STEPS, NO_PROGRESS_STEPS_FULL, ProgressMonitor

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
