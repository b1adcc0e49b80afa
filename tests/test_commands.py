"""Scene commands in the episode: a new goal or desired speed takes effect at the next step."""

from __future__ import annotations

import pathlib

import pytest

from scenes import parse_scene
from sim.episode import EpisodeOptions, commands_in_time_order, default_time_limit_s, run_episode


def scene_with(commands: list[dict], goal=(3.0, 0.0, 0.0), velocity=0.375):
    data = {
        "start": {"pose": [0.0, 0.0, 0.0]},
        "goal": {"pose": list(goal), "velocity": velocity},
        "commands": commands,
    }
    return parse_scene(data, source="commanded.toml", folder=pathlib.Path("."))


def run(scene, tmp_path, **kw):
    """The walking alone (no prediction/optimisation), as in tests/test_episode.py."""
    kw.setdefault("optimizer", None)
    options = EpisodeOptions(out_dir=tmp_path / "out", progress=False, record=False, **kw)
    return run_episode(scene, options).summary


def test_commands_in_time_order_is_stable():
    scene = scene_with(
        [
            {"time": 2.0, "velocity": 0.2},
            {"time": 0.0, "goal": [1, 0, 0]},
            {"time": 2.0, "goal": [2, 0, 0]},
        ]
    )
    ordered = commands_in_time_order(scene)
    assert [c.time_s for c in ordered] == [0.0, 2.0, 2.0]
    assert ordered[1].velocity_mps == 0.2 and ordered[2].goal.x == 2.0  # file order kept


def test_time_limit_covers_commanded_goals():
    plain = scene_with([])
    assert default_time_limit_s(plain) == pytest.approx(30.0 + 3.0 * 3.0 / 0.375)
    # at 10 s: 1 m to the left (path 3 m + 1 m), then slower: 0.2 m/s over the whole path
    commanded = scene_with([{"time": 10.0, "goal": [3, 1, 0]}, {"time": 12.0, "velocity": 0.2}])
    assert default_time_limit_s(commanded) == pytest.approx(12.0 + 30.0 + 3.0 * 4.0 / 0.2)


@pytest.mark.episode
def test_velocity_command_changes_step_time_from_the_next_step(tmp_path):
    # v = 0.375 m/s: steps of about 0.27-0.3 m take 0.7-0.8 s (eq. 9); from 2 s on
    # v = 0.2 m/s: over 1.3 s, clipped to T_step,max = 1.2 s
    scene = scene_with([{"time": 2.0, "velocity": 0.2}, {"time": 0.0, "velocity": 0.375}])
    s = run(scene, tmp_path, time_limit_s=6.0)
    applied = s["commands_applied"]
    assert [a["time_s"] for a in applied] == [0.0, 2.0]  # in time order
    assert applied[0]["applied_at_s"] == 0.0 and applied[0]["step_index"] == 0
    k = applied[1]["step_index"]
    assert 2.0 <= applied[1]["applied_at_s"] <= 2.0 + 0.8 + 1e-9  # the next step boundary
    assert k is not None and 2 <= k < len(s["steps"])
    before, after = s["steps"][:k], s["steps"][k:]
    assert all(0.7 <= step["step_time_s"] <= 0.8 + 1e-9 for step in before)
    assert all(step["step_time_s"] == pytest.approx(1.2, abs=2e-3) for step in after)


@pytest.mark.episode
def test_goal_command_after_the_stop_walks_on(tmp_path):
    # the robot reaches 0.6 m within ~4 s and stands; the command at 7 s sends it to 1.2 m
    scene = scene_with([{"time": 7.0, "goal": [1.2, 0.0, 0.0]}], goal=(0.6, 0.0, 0.0), velocity=0.3)
    s = run(scene, tmp_path)
    assert s["stop_reason"] == "goal" and not s["fell"]
    assert s["reached_goal"]  # judged against the final goal, 0.6 m beyond the first
    (applied,) = s["commands_applied"]
    # standing, the robot plans again after every stop pattern (1.7 s)
    assert 7.0 <= applied["applied_at_s"] <= 7.0 + 1.7 + 1e-9
    k = applied["step_index"]
    assert k is not None and k >= 2
    assert all(step["target"][0] <= 0.6 + 0.02 for step in s["steps"][:k])
    assert max(step["target"][0] for step in s["steps"][k:]) == pytest.approx(1.2, abs=0.02)
    assert s["sim_time_s"] > applied["applied_at_s"] + 1.0


@pytest.mark.episode
def test_command_with_nothing_left_to_walk_has_no_step(tmp_path):
    # the new goal is where the robot stands: no step follows the command
    scene = scene_with([{"time": 0.5, "goal": [0.0, 0.0, 0.0]}], goal=(0.0, 0.0, 0.0))
    s = run(scene, tmp_path)
    assert s["stop_reason"] == "goal" and s["steps"] == []
    assert s["commands_applied"][0]["step_index"] is None
    assert s["commands_applied"][0]["applied_at_s"] >= 0.5
