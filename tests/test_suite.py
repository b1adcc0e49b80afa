"""`lola suite`: the table and JSON writers on synthetic summaries, and one tiny real run."""

from __future__ import annotations

import argparse
import json

import pytest

from scripts import suite
from scripts.exceptions import UsageError


def summary(scene="a", reached=True, fell=False, collisions=0, expect="reached", stop=None):
    steps = [
        {
            "index": i,
            "step_time_s": 0.8,
            "plan_time_s": t,
            "cost_ref": ref,
            "cost_opt": opt,
            "feasible_ref": feasible,
            "feasible_opt": True,  # the infeasible heuristic set was repaired
        }
        for i, (t, ref, opt, feasible) in enumerate(
            [(0.1, 2.0, 1.0, True), (0.4, 4.0, 3.0, False), (1.2, 1.0, 1.0, True)]
        )
    ]
    return {
        "scene": scene,
        "seed": 0,
        "reached_goal": reached,
        "fell": fell,
        "stop_reason": stop or ("goal" if reached else "fell" if fell else "time_limit"),
        "expect": expect,
        "collisions": [{"robot_geom": "x", "other_geom": "bar"}] * collisions,
        "steps": steps,
        "metrics": {
            "real_time_factor": 0.5,
            "min_clearance_m": {"bar": 0.05, "post": 0.02},
            "joint_limit_excess_deg": {"joint": "left_knee", "deg": 0.3 * collisions - 1.0},
        },
    }


def records():
    rec = []
    for mode in suite.MODES:
        rec.append({"scene": "a", "mode": mode, "seed": 0, "summary": summary()})
        rec.append({"scene": "a", "mode": mode, "seed": 1, "summary": summary(collisions=2)})
        rec.append({"scene": "b", "mode": mode, "seed": 0, "summary": summary("b", False, True)})
        rec.append(
            {
                "scene": "u",
                "mode": mode,
                "seed": 0,
                "summary": summary("u", False, expect="unreachable", stop="unreachable"),
            }
        )
        rec.append({"scene": "bad", "mode": mode, "seed": None, "error": "SceneError: broken"})
    return rec


def test_rows_totals_and_ratios():
    result = suite.aggregate(records())
    rows = {(r["scene"], r["mode"]): r for r in result["rows"]}
    a = rows["a", "optimized"]
    assert (a["episodes"], a["goal"], a["fell"], a["collisions"], a["collision_episodes"]) == (
        2,
        2,
        0,
        2,
        1,
    )
    assert a["min_clearance_m"] == 0.02
    assert a["infeasible_ref_steps"] == 2 and a["steps"] == 6
    assert a["repaired_steps"] == 2 and a["executed_infeasible_steps"] == 0
    assert a["joint_limit_excess_deg_max"] == pytest.approx(-0.4)
    assert a["mean_cost_ratio"] == pytest.approx((0.5 + 0.75 + 1.0) / 3)
    assert rows["a", "heuristic"]["mean_cost_ratio"] is None
    assert a["plan_time_ms_median"] == pytest.approx(400.0)
    assert a["plan_time_ms_max"] == pytest.approx(1200.0)
    assert a["budget_ratio_max"] == pytest.approx(1.5)
    assert rows["u", "heuristic"]["goal"] == 1  # the expected unreachable stop is a success
    assert rows["b", "heuristic"]["goal"] == 0 and rows["b", "heuristic"]["fell"] == 1
    bad = rows["bad", "optimized"]
    assert bad["episodes"] == 0 and bad["errors"] == [{"seed": None, "error": "SceneError: broken"}]
    for mode in suite.MODES:
        assert result["totals"][mode] == {
            "episodes": 4,
            "goal": 3,
            "fell": 1,
            "collisions": 2,
            "collision_episodes": 1,
            "errors": 1,
            "infeasible_ref_steps": 4,
            "repaired_steps": 4,
            "executed_infeasible_steps": 0,
            "joint_limit_excess_deg_max": pytest.approx(-0.4),
            "over_budget": 4,  # step 2 plans 1.2 s of its 0.8 s
        }


def test_markdown_and_json_writers(tmp_path):
    content = suite.write_suite(tmp_path, records(), {"modes": list(suite.MODES)})
    md = (tmp_path / "suite.md").read_text()
    assert "| bad | heuristic | error: SceneError: broken |" in md
    assert (
        "| a | optimized | 2/2 | 0 | 2 (1) | 0.020 | 2/6 | 0.750 | 400 / 1200 | 1.50 | 0.50 | "
        "**2** (seed 0, 1) |" in md
    )
    assert "| u | heuristic | 1/1 (unreachable expected) |" in md
    assert "| heuristic | 4 | 3 | 1 | 2 | 1 | 1 |" in md
    stored = json.loads((tmp_path / "suite.json").read_text())
    assert stored["totals"] == content["totals"]
    assert len(stored["episodes"]) == len(records())
    assert stored["episodes"][-1]["error"] == "SceneError: broken"


def test_bad_modes_are_usage_errors():
    assert suite.parse_modes("optimized, heuristic") == ("optimized", "heuristic")
    with pytest.raises(UsageError, match="valid modes"):
        suite.parse_modes("heuristic,fancy")


def parse(argv):
    parser = argparse.ArgumentParser()
    suite.add_suite_parser(parser.add_subparsers())
    return parser.parse_args(["suite", *argv])


def test_tiny_scene_in_both_modes(tmp_path, capsys, steps_in_place_toml):
    scene = tmp_path / "tiny.toml"
    scene.write_text(steps_in_place_toml(0))
    broken = tmp_path / "broken.toml"
    broken.write_text("[start]\npose = [0.0, 0.0]\n")
    out = tmp_path / "out"
    args = parse([str(scene), str(broken), "--deterministic", "--workers", "1", "--quiet"])
    args.out = str(out)
    assert suite.cmd_suite(args) == 0
    content = json.loads((out / "suite.json").read_text())
    rows = {(r["scene"], r["mode"]): r for r in content["rows"]}
    for mode in suite.MODES:
        row = rows["tiny", mode]
        assert row["errors"] == [] and row["episodes"] == 1 and row["goal"] == 1, row
        assert row["steps"] == 2 and row["fell"] == 0
        folder = out / "tiny" / mode / "seed0"
        assert (folder / "summary.json").is_file()
        assert not (folder / "recording.rrd").exists()
        assert rows["broken", mode]["errors"][0]["error"].startswith("SceneError")
    assert rows["tiny", "optimized"]["mean_cost_ratio"] <= 1.0
    assert rows["tiny", "heuristic"]["mean_cost_ratio"] is None
    assert "error: SceneError" in (out / "suite.md").read_text()
    assert "heuristic: 1/1 goals" in capsys.readouterr().out


def test_the_budget_ratio_leaves_out_the_step_planned_standing():
    """The first plan, made standing, has its search's own limit: a 3.5 s first plan of a
    0.8 s step is not a walking step over its budget."""
    recs = records()
    for rec in recs:
        if "summary" in rec:
            first = {"index": -1, "step_time_s": 0.8, "plan_time_s": 3.5, "standing": True}
            rec["summary"]["steps"].insert(0, first)
    rows = {(r["scene"], r["mode"]): r for r in suite.aggregate(recs)["rows"]}
    assert rows["a", "optimized"]["budget_ratio_max"] == pytest.approx(1.5)
    assert rows["a", "optimized"]["plan_time_ms_max"] == pytest.approx(3500.0)
