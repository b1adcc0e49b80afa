"""The episode's end conditions and scene commands, on hand-made states."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from scenes import parse_scene
from sim.commands import CommandQueue
from sim.end_conditions import FALL_TILT_RAD, STILL_TIME_S, EndConditions
from sim.planning_budget import NO_TIME_TO_SEARCH

TORSO = 1
Z0 = 1.0


class _NoFloorTouch:
    floor_touching: list = []


def _data(t_s: float, z_m: float = Z0, tilt_rad: float = 0.0, speed_mps: float = 0.0):
    xmat = np.zeros((2, 9))
    c, s = math.cos(tilt_rad), math.sin(tilt_rad)
    xmat[TORSO] = [1, 0, 0, 0, c, -s, 0, s, c]  # tilted about x
    xpos = np.zeros((2, 3))
    xpos[TORSO, 2] = z_m
    vel = np.zeros((2, 3))
    vel[TORSO, 0] = speed_mps
    return SimpleNamespace(time=t_s, xmat=xmat, xpos=xpos, subtree_linvel=vel)


def _plan(is_stop: bool, reached: bool = False):
    return SimpleNamespace(
        is_stop=is_stop, footsteps=SimpleNamespace(reached_goal=reached, reason="no_path")
    )


def _ends(limit_s: float = 10.0) -> EndConditions:
    return EndConditions(TORSO, Z0, _NoFloorTouch(), limit_s)


def test_a_fall_ends_the_episode():
    walking = _plan(is_stop=False)
    ends = _ends()
    assert not ends.after_tick(_data(1.0, z_m=0.7), walking, False, False)
    assert ends.after_tick(_data(1.0, z_m=0.5), walking, False, False)
    assert (ends.stop_reason, ends.fell) == ("fell", True)
    ends = _ends()
    assert ends.after_tick(_data(1.0, tilt_rad=FALL_TILT_RAD + 0.01), walking, False, False)
    assert ends.fell


def test_the_time_limit_ends_the_episode():
    ends = _ends(limit_s=2.0)
    assert not ends.after_tick(_data(1.999), _plan(False), False, False)
    assert ends.after_tick(_data(2.0), _plan(False), False, False)
    assert ends.stop_reason == "time_limit" and not ends.fell


def test_the_goal_needs_a_still_robot_and_no_pending_command():
    ends = _ends()
    stop = _plan(is_stop=True, reached=True)
    assert not ends.after_tick(_data(2.5, speed_mps=0.05), stop, False, False)
    assert ends.still_since is None
    assert not ends.after_tick(_data(3.0), stop, False, False)
    assert not ends.after_tick(_data(3.0 + STILL_TIME_S - 0.01), stop, False, False)
    # a command still to come: the robot stands on
    assert not ends.after_tick(_data(3.0 + STILL_TIME_S), stop, True, False)
    assert ends.after_tick(_data(3.0 + STILL_TIME_S), stop, False, False)
    assert ends.stop_reason == "goal"


def test_unreachable_waits_for_moving_obstacles():
    stop = _plan(is_stop=True, reached=False)
    ends = _ends()
    ends.after_tick(_data(0.0), stop, False, True)
    # with moving obstacles the stop pattern ends (to plan again) without a stop reason
    assert ends.after_tick(_data(STILL_TIME_S), stop, False, True)
    assert ends.stop_reason is None
    ends.after_stop(stop, False, True)
    assert ends.stop_reason is None
    ends.after_stop(stop, False, False)
    assert ends.stop_reason == "unreachable" and "no_path" in ends.message


def test_commands_apply_in_time_order_and_name_their_first_step():
    scene = parse_scene(
        {
            "start": {"pose": [0.0, 0.0, 0.0]},
            "goal": {"pose": [2.0, 0.0, 0.0], "velocity": 0.3},
            "commands": [
                {"time": 4.0, "velocity": 0.2},
                {"time": 1.0, "goal": [1.0, 1.0, 0.0]},
            ],
        },
        source="commands",
        folder=Path("."),
    )
    queue = CommandQueue(scene)
    assert [c.time_s for c in queue.pending] == [1.0, 4.0]
    speeds = []
    unit = SimpleNamespace(set_velocity=speeds.append)
    goal = queue.apply_due(0.5, 0, scene.goal, unit)
    assert goal == scene.goal and queue.applied == []
    goal = queue.apply_due(1.2, 2, goal, unit)
    assert (goal.x, goal.y) == (1.0, 1.0) and speeds == []
    goal = queue.apply_due(5.0, 6, goal, unit)
    assert speeds == [0.2] and not queue.pending
    assert queue.summary(n_steps=6) == [
        {"time_s": 1.0, "applied_at_s": 1.2, "step_index": 2},
        {"time_s": 4.0, "applied_at_s": 5.0, "step_index": None},  # no step after it
    ]


def test_the_stop_for_want_of_time_to_search_ends_nothing():
    stop = SimpleNamespace(
        is_stop=True, footsteps=SimpleNamespace(reached_goal=False, reason=NO_TIME_TO_SEARCH)
    )
    ends = _ends()
    ends.after_tick(_data(1.0), stop, False, False)
    assert ends.after_tick(_data(1.0 + STILL_TIME_S), stop, False, False)
    assert ends.stop_reason is None  # at rest: plan again, standing
    ends.after_stop(stop, False, False)
    assert ends.stop_reason is None
    ends.after_stop(_plan(is_stop=True), False, False)  # any other stop short of the goal
    assert ends.stop_reason == "unreachable"


def test_a_standing_search_that_ran_out_ends_search_limit_not_unreachable():
    from sim.planning_budget import SEARCH_RAN_OUT

    ran_out = SimpleNamespace(
        is_stop=True, footsteps=SimpleNamespace(reached_goal=False, reason=SEARCH_RAN_OUT)
    )
    ends = _ends()
    ends.after_tick(_data(1.0), ran_out, False, False)
    assert ends.after_tick(_data(1.0 + STILL_TIME_S), ran_out, False, False)
    assert ends.stop_reason is None  # the walking search ran out: search on, standing
    limit = SimpleNamespace(
        is_stop=True, footsteps=SimpleNamespace(reached_goal=False, reason="limit")
    )
    ends.after_stop(limit, False, True)  # obstacles move: the way may open
    assert ends.stop_reason is None
    ends.after_stop(limit, False, False)
    assert ends.stop_reason == "search_limit"
    assert "not shown unreachable" in ends.message
    ends = _ends()
    ends.after_tick(_data(1.0), limit, False, False)
    assert ends.after_tick(_data(1.0 + STILL_TIME_S), limit, False, False)
    assert ends.stop_reason == "search_limit"
