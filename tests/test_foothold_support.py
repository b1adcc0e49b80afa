"""A sole's support: the floor or one walkable top, fully, with the edge margin; explicit
footsteps onto a platform take its height, and one half on it is bad input."""

from __future__ import annotations

import math

import pytest

from planner.exceptions import PlanningError
from planner.explicit_footsteps import ExplicitFootsteps
from planner.foothold_support import EDGE_MARGIN_M, grown_sole, support_height_m
from planner.step_over import SOLE_BACK_M, SOLE_FRONT_M, SOLE_WIDTH_M
from scenes import Footstep, Obstacle, Pose2D
from scripts.cli import main

PLATFORM = Obstacle("platform", "box", (1.15, 0.0, 0.05), size=(1.2, 1.0, 0.1), walkable=True)
BAR = Obstacle("bar", "box", (3.0, 0.0, 0.05), size=(0.1, 1.0, 0.1))  # not walkable


def test_the_grown_sole_is_the_sole_rectangle_and_the_margin():
    centre, axes, half = grown_sole(1.0, 2.0, math.pi / 2, margin_m=0.0)
    # yawed by 90 degrees: along the sole is +y
    assert axes[0] == pytest.approx([0.0, 1.0])
    assert centre == pytest.approx([1.0, 2.0 + 0.5 * (SOLE_FRONT_M - SOLE_BACK_M)])
    assert half == pytest.approx([0.5 * (SOLE_BACK_M + SOLE_FRONT_M), 0.5 * SOLE_WIDTH_M])
    assert grown_sole(1.0, 2.0, 0.0)[2] == pytest.approx(half + EDGE_MARGIN_M)


def test_a_small_top_under_the_middle_of_the_sole_is_seen():
    post = Obstacle("post", "box", (0.12, 0.0, 0.05), size=(0.08, 0.08, 0.1), walkable=True)
    assert support_height_m([post], 0.0, 0.0, 0.0) is None  # not the floor, not on it
    corner = Obstacle("c", "box", (0.3, 0.2, 0.05), yaw=0.785, size=(0.2, 0.2, 0.1), walkable=True)
    # only the yawed box's corner pokes in under the sole's toe
    assert support_height_m([corner], 0.15, 0.0, 0.0) is None
    assert support_height_m([corner], 0.0, -0.1, 0.0) == 0.0


def test_support_is_the_floor_one_top_or_none():
    front = 0.55  # the platform's front edge
    assert support_height_m([PLATFORM], 0.25, 0.0, 0.0) == 0.0
    assert support_height_m([PLATFORM], 1.0, 0.0, 0.0) == pytest.approx(0.1)
    assert support_height_m([PLATFORM, BAR], 3.0, 0.0, 0.0) == 0.0  # a bar is no surface
    # the heel just inside the margin: supported; 1 mm less: not
    inside = front + SOLE_BACK_M + EDGE_MARGIN_M
    assert support_height_m([PLATFORM], inside + 1e-3, 0.0, 0.0) == pytest.approx(0.1)
    assert support_height_m([PLATFORM], inside - 1e-3, 0.0, 0.0) is None
    # on the floor the toe must stay the margin away from the platform's front face
    outside = front - SOLE_FRONT_M - EDGE_MARGIN_M
    assert support_height_m([PLATFORM], outside - 1e-3, 0.0, 0.0) == 0.0
    assert support_height_m([PLATFORM], outside + 1e-3, 0.0, 0.0) is None


def test_a_sole_across_two_tops_is_not_supported():
    a = Obstacle("a", "box", (0.0, 0.0, 0.05), size=(0.5, 1.0, 0.1), walkable=True)
    b = Obstacle("b", "box", (0.58, 0.0, 0.05), size=(0.5, 1.0, 0.1), walkable=True)
    joined = Obstacle("c", "box", (0.5, 0.0, 0.05), size=(0.5, 1.0, 0.1), walkable=True)
    assert support_height_m([a, b], 0.22, 0.0, 0.0) is None  # 8 cm gap under the arch
    assert support_height_m([a, joined], 0.22, 0.0, 0.0) is None  # conservative
    assert support_height_m([a, joined], 0.5, 0.0, 0.0) == pytest.approx(0.1)  # inside c
    low = Obstacle("low", "box", (0.5, 0.0, 0.025), size=(0.6, 1.0, 0.05), walkable=True)
    assert support_height_m([low, joined], 0.5, 0.0, 0.0) == pytest.approx(0.1)  # c on top


def steps(*xs):
    feet = ("left", "right")
    return [
        Footstep(feet[i % 2], Pose2D(x, 0.095 * (1 - 2 * (i % 2)), 0.0)) for i, x in enumerate(xs)
    ]


def test_explicit_footsteps_take_the_height_of_the_top_they_stand_on():
    planner = ExplicitFootsteps(steps(0.25, 0.25, 0.75, 0.75), surfaces=[PLATFORM, BAR])
    assert [f.z for f in planner.footholds] == pytest.approx([0.0, 0.0, 0.1, 0.1])
    flat = ExplicitFootsteps(steps(0.25, 0.25, 0.75, 0.75), surfaces=[BAR])
    assert [f.z for f in flat.footholds] == [0.0] * 4  # no walkable top: the floor


def test_a_footstep_half_on_a_top_is_a_planning_error():
    with pytest.raises(
        PlanningError, match=r"footsteps\[2\] .* not fully on one surface.*'platform'"
    ):
        ExplicitFootsteps(steps(0.25, 0.25, 0.55, 0.55), surfaces=[PLATFORM])


SCENE = """
[start]
pose = [0.0, 0.0, 0.0]
[goal]
pose = [0.75, 0.0, 0.0]
velocity = 0.3
[[obstacles]]
name = "platform"
shape = "box"
size = [1.2, 1.0, 0.1]
pos = [1.15, 0.0, 0.05]
walkable = true
[[footsteps]]
foot = "left"
pose = [0.25, 0.095, 0.0]
[[footsteps]]
foot = "right"
pose = [0.25, -0.095, 0.0]
[[footsteps]]
foot = "left"
pose = [{x}, 0.095, 0.0]
"""


def test_validate_names_the_footstep_off_the_edge(tmp_path, capsys):
    good, bad = tmp_path / "good.toml", tmp_path / "bad.toml"
    good.write_text(SCENE.format(x=0.75))
    bad.write_text(SCENE.format(x=0.6))
    assert main(["validate", str(good)]) == 0
    assert main(["validate", str(bad)]) == 2
    out = capsys.readouterr()
    line = [ln for ln in (out.out + out.err).splitlines() if ln.startswith("bad")]
    assert len(line) == 1 and "footsteps[2]" in line[0] and "inside a walkable top" in line[0]
