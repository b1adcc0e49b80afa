"""Headless MuJoCo episodes: the robot walks, reaches the goal, survives a push."""

import json
import subprocess
import sys

import pytest

from scenes import load_scene, resolve_scene
from sim.episode import EpisodeOptions, run_episode

SUMMARY_KEYS = {
    "scene",
    "seed",
    "reached_goal",
    "fell",
    "stop_reason",
    "collisions",
    "steps",
    "sim_time_s",
    "wall_time_s",
}
STEP_KEYS = {"index", "swing_foot", "target", "step_time_s", "plan_time_s"}


def run(name, tmp_path, **kw):
    """An episode of the walking alone (no prediction/optimisation: tested elsewhere)."""
    kw.setdefault("optimizer", None)
    options = EpisodeOptions(out_dir=tmp_path / name, progress=False, **kw)
    return run_episode(load_scene(resolve_scene(name)), options)


@pytest.mark.episode
def test_flat_reaches_goal_without_fall_or_collision(tmp_path):
    result = run("flat", tmp_path)
    s = json.loads((tmp_path / "flat" / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(s)
    assert s["stop_reason"] == "goal" and s["reached_goal"] and not s["fell"]
    assert s["collisions"] == []
    assert all(STEP_KEYS <= set(step) for step in s["steps"])
    # about 0.3 m steps: eq. (9) with v = 0.375 m/s puts them between 0.7 and 0.8 s
    assert all(0.7 <= step["step_time_s"] <= 0.8 + 1e-9 for step in s["steps"])
    assert (tmp_path / "flat" / "recording.rrd").stat().st_size > 10_000
    assert result.summary["metrics"]["foothold_error_m_mean"] < 0.03


#: The shipped push (8 N s) scaled so that the stabiliser makes the difference: with the
#: servos' torque feed-forward on the loaded joints the robot also absorbs the shipped push
#: without the stabiliser (measured, no prediction: without it the robot survives 1.5 times
#: the push and falls at 1.7; with it it survives 1.9 times and falls at 2).
PUSH_SCALE = 1.8


def strong_push_scene(tmp_path):
    """The `push` scene with its push PUSH_SCALE times as strong, as a scene file."""
    text = resolve_scene("push").read_text()
    assert "force = [0.0, 80.0, 0.0]" in text
    path = tmp_path / "strong_push.toml"
    strong = f"force = [0.0, {80 * PUSH_SCALE}, 0.0]"
    path.write_text(text.replace("force = [0.0, 80.0, 0.0]", strong))
    return path


@pytest.mark.episode
def test_push_survived_with_stabilizer_not_without(tmp_path):
    scene = load_scene(strong_push_scene(tmp_path))
    impulse = sum(abs(p.force_n[1]) * p.duration_s for p in scene.pushes)
    assert impulse >= 14.0
    options = {"progress": False, "record": False, "optimizer": None}
    with_stab = run_episode(scene, EpisodeOptions(out_dir=tmp_path / "stab", **options))
    assert not with_stab.summary["fell"] and with_stab.summary["reached_goal"]
    without = run_episode(
        scene, EpisodeOptions(out_dir=tmp_path / "nostab", stabilizer=False, **options)
    )
    assert without.summary["fell"] and without.summary["stop_reason"] == "fell"


def test_run_check_exit_codes(tmp_path):
    def lola(*args):
        return subprocess.run(
            [sys.executable, "-m", "scripts.cli", *args],
            capture_output=True,
            text=True,
            timeout=600,
        )

    push = str(strong_push_scene(tmp_path))
    out = str(tmp_path / "a")
    r = lola("run", push, "--no-stabilizer", "--no-optimize", "--check", "--quiet", "--out", out)
    assert r.returncode == 1, r.stderr
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["fell"]
    r = lola("run", "nowhere", "--check")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    r = lola("run", "flat", "--seed", "-1")
    assert r.returncode == 2 and "seed" in r.stderr


@pytest.mark.episode
@pytest.mark.parametrize("name", ["curve", "turn_in_place", "heavy_upper_body"])
def test_curve_turn_and_model_error_reach_goal(tmp_path, name):
    s = run(name, tmp_path, record=False).summary
    assert not s["fell"] and s["reached_goal"] and s["stop_reason"] == "goal", s["stop_reason"]


@pytest.mark.episode
def test_a_step_without_a_feasible_set_is_not_executed(tmp_path):
    """With a verdict no set can pass (a task error of at most 0 m), the optimised mode
    takes no step: the first step is rejected, the robot stands, the episode is unreachable
    with reason no_feasible_step. The heuristic mode, told the same, walks its steps."""
    from dataclasses import replace

    from optimizer.prediction import PredictionConfig
    from optimizer.step_optimizer import StepOptimizerConfig

    strict = PredictionConfig(max_task_error_m=0.0)
    cfg = StepOptimizerConfig(deterministic=True, max_integrations=8, prediction=strict)
    run("flat", tmp_path, optimizer=cfg, record=False)
    s = json.loads((tmp_path / "flat" / "summary.json").read_text())
    assert s["steps"] == [] and len(s["rejected_steps"]) == 1
    assert s["rejected_steps"][0]["feasible_opt"] is False
    assert s["stop_reason"] == "unreachable" and "no_feasible_step" in s["stop_message"]
    assert not s["fell"] and s["collisions"] == []
    out = tmp_path / "heuristic"
    run("flat", out, optimizer=replace(cfg, optimize=False), record=False, time_limit_s=3.0)
    h = json.loads((out / "flat" / "summary.json").read_text())
    assert h["rejected_steps"] == [] and len(h["steps"]) >= 2
    assert all(step["feasible_opt"] is False for step in h["steps"])


def test_check_fails_on_a_joint_past_its_margined_range_by_more_than_the_tolerance(tmp_path):
    """`--check` (EpisodeResult.ok): a simulated joint more than JOINT_EXCESS_TOLERANCE_DEG
    past its margined range fails an episode that reached its goal cleanly."""
    from sim.episode import EpisodeResult
    from sim.joint_monitor import JOINT_EXCESS_TOLERANCE_DEG

    def result(excess_deg: float, **changes) -> EpisodeResult:
        summary = {
            "fell": False,
            "collisions": [],
            "reached_goal": True,
            "stop_reason": "goal",
            "expect": "reached",
            "metrics": {"joint_limit_excess_deg": {"joint": "pelvis_adduction", "deg": excess_deg}},
        }
        return EpisodeResult(summary | changes, tmp_path)

    assert result(-2.0).ok and result(JOINT_EXCESS_TOLERANCE_DEG - 0.01).ok
    assert not result(JOINT_EXCESS_TOLERANCE_DEG + 0.01).ok
    assert not result(0.0, fell=True).ok and not result(0.0, reached_goal=False).ok
    unreachable = {"expect": "unreachable", "reached_goal": False, "stop_reason": "unreachable"}
    assert result(0.5, **unreachable).ok and not result(1.5, **unreachable).ok
