"""`lola report`: the figure and table writers on synthetic results, and one tiny real run."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest
from PIL import Image

from scenes import Obstacle, Pose2D, SceneError
from scripts import report, report_figures
from scripts.exceptions import UsageError
from sim.episode import StepDetail

PNGS = ("fig4_swing.png", "fig6_steps.png", "fig7_costs.png")


def _swing(n: int, height: float, x0: float, x1: float) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)
    return np.stack([x0 + (x1 - x0) * s, np.full(n, 0.1), height * np.sin(np.pi * s)], axis=1)


def synthetic(variant: str, n_steps: int = 5, over: int = 2, fell: bool = False):
    """An EpisodeResult look-alike; step `over` has the raised heuristic swing height."""
    steps, details = [], []
    for i in range(n_steps):
        dz = 0.15 if i == over else 0.03
        h_ref, h_opt = 0.88, 0.885
        if variant == "n3":
            ref = {"dz": dz, "dy": 0.0, "H": h_ref}
            opt = {"dz": dz + 0.01, "dy": 0.01, "H": h_opt}
        else:
            ref = {"vertical": [0.8 * dz, dz, 0.8 * dz], "sagittal": [0, 0, 0], "H": h_ref}
            opt = {"vertical": [0.8 * dz, dz + 0.02, 0.8 * dz], "sagittal": [0, 0, 0], "H": h_opt}
        cost_ref = 1.0 + i
        history = [cost_ref, 0.8 * cost_ref, 0.7 * cost_ref]
        foot = "left" if i % 2 == 0 else "right"
        steps.append(
            {
                "index": i,
                "swing_foot": foot,
                "target": [0.3 * (i + 1), 0.095 if foot == "left" else -0.095, 0.0, 0.0],
                "step_time_s": 0.8,
                "plan_time_s": 0.1,
                "params_ref": ref,
                "params_opt": opt,
                "cost_ref": cost_ref,
                "cost_opt": history[-1],
                "iterations": 2,
                "accepted_steps": 2,
                "feasible_ref": True,
                "reason_ref": "",
                "reinit": False,
                "predict_time_s": 0.01,
                "cost_history": history,
            }
        )
        n = 90
        t = 10.0 + 0.8 * i + np.linspace(0.0, 0.8, n)
        details.append(
            StepDetail(
                index=i,
                swing_foot=foot,
                t_s=t,
                swing_ref_m=_swing(n, dz, 0.3 * (i - 1), 0.3 * (i + 1)),
                swing_opt_m=_swing(n, dz + 0.02, 0.3 * (i - 1), 0.3 * (i + 1)),
                predicted_soles_m=np.zeros((n - 1, 2, 3)),
                predicted_min_distance_m=np.full(n - 1, 0.05 if i == over else 0.5),
                cost_history=history,
            )
        )
    summary = {
        "scene": "synthetic",
        "reached_goal": not fell,
        "fell": fell,
        "stop_reason": "fell" if fell else "goal",
        "collisions": [],
        "steps": steps,
    }
    return report.ReportInput(summary=summary, step_details=details)


BAR = Obstacle(name="bar", shape="box", pos=(0.75, 0.0, 0.055), size=(0.12, 0.8, 0.11))
POLE = Obstacle(
    name="pole", shape="capsule", pos=(1.2, 0.5, 0.3), radius=0.03, length=0.4, axis=(0, 1, 0)
)


def _check_png(path):
    assert path.stat().st_size > 5_000
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        w, h = im.size
    assert 600 <= w <= 1600 and 300 <= h <= 1000, (w, h)


def test_stepping_over_step_rule():
    assert report_figures.stepping_over_step(synthetic("n3", over=3)) == 3
    assert report_figures.stepping_over_step(synthetic("n7", over=1)) == 1
    flat = synthetic("n3", over=-1)  # all dz equal, no obstacles: the highest V_ref
    assert report_figures.stepping_over_step(flat) == 4
    assert report_figures.stepping_over_step(report.ReportInput(summary={"steps": []})) is None
    # equal dz: the heuristic swing paths passing over an obstacle win, then the higher V_ref
    # (synthetic step i swings from x = 0.3 (i - 1) to 0.3 (i + 1) at y = 0.1)
    assert report_figures.stepping_over_step(flat, obstacles=(BAR,)) == 3  # bar x 0.69..0.81: 2, 3
    post = Obstacle(name="post", shape="box", pos=(0.0, 0.1, 0.05), size=(0.05, 0.05, 0.1))
    assert report_figures.stepping_over_step(flat, obstacles=(post,)) == 1  # over it: steps 0, 1
    outline = [report_figures.obstacle_outline(post)]
    assert report_figures.swing_obstacle_distance(_swing(30, 0.1, -0.3, 0.3), outline) == 0.0
    assert math.isclose(
        report_figures.swing_obstacle_distance(_swing(30, 0.1, 0.3, 0.9), outline), 0.275
    )
    assert report_figures.swing_obstacle_distance(_swing(30, 0.1, 0.3, 0.9), []) is None


def test_figures_and_table_from_synthetic_results(tmp_path):
    results = {"n7": synthetic("n7"), "n3": synthetic("n3"), "heuristic": synthetic("n3")}
    scene = argparse.Namespace(name="synthetic", obstacles=(BAR, POLE), start=Pose2D(0, 0, 0))
    rep = report.write_report(tmp_path, results, scene)
    for name in PNGS:
        _check_png(tmp_path / name)
    assert rep["fig4"]["n7"]["step"] == 2 and rep["fig4"]["n3"]["step"] == 2
    assert rep["fig4"]["n7"]["t_s"][0] == 0.0  # time within the step
    assert rep["fig4"]["n7"]["max_z_opt_m"] > rep["fig4"]["n7"]["max_z_ref_m"]
    assert sorted(rep["fig7"]["n3"]["costs"]) == ["1", "2", "3"]
    assert [f["index"] for f in rep["fig6"]["footholds"]] == [0, 1, 2, 3, 4]
    assert len(rep["fig6"]["obstacles"]) == 2

    table = (tmp_path / "fig10_table.md").read_text()
    rows = [ln for ln in table.splitlines() if ln.startswith("| ") and ln[2].isdigit()]
    assert len(rows) == 5
    assert rows[2].split("|")[1:5] == [" 2 ", " 0.150 ", " 0.880 ", " 0.160 "]
    expected = np.mean([0.7] * 5)
    assert f"Mean V_opt/V_ref: {expected:.3f}" in table
    assert math.isclose(rep["fig10"]["mean_V_opt_over_V_ref"], expected)
    assert "FELL" not in table

    saved = json.loads((tmp_path / "report.json").read_text())
    assert set(saved["episodes"]) == {"n7", "n3", "heuristic"}
    assert saved["fig10"]["rows"][2]["dz_ref_m"] == 0.15


def test_failed_episode_still_drawn_and_stated(tmp_path):
    n3 = synthetic("n3", n_steps=2, over=1, fell=True)
    n3.summary["steps"][1]["cost_ref"] = float("inf")  # not counted in the mean
    rep = report.write_report(tmp_path, {"n3": n3, "n7": None})
    for name in PNGS:
        _check_png(tmp_path / name)
    table = (tmp_path / "fig10_table.md").read_text()
    assert "failed" in table and "FELL" in table
    assert math.isclose(rep["fig10"]["mean_V_opt_over_V_ref"], 0.7)
    assert json.loads((tmp_path / "report.json").read_text())["episodes"]["n3"]["fell"]


def test_empty_episode_still_drawn(tmp_path):
    empty = report.ReportInput(summary={"fell": True, "stop_reason": "fell", "steps": []})
    rep = report.write_report(tmp_path, {"n3": empty, "n7": empty})
    for name in PNGS:
        _check_png(tmp_path / name)
    assert rep["fig10"]["mean_V_opt_over_V_ref"] is None


def test_obstacle_outlines():
    box = report_figures.obstacle_outline(BAR)
    assert np.allclose(np.ptp(box, axis=0), [0.12, 0.8])
    capsule = report_figures.obstacle_outline(POLE)
    assert np.allclose(np.ptp(capsule, axis=0), [0.06, 0.46], atol=1e-3)
    cyl = Obstacle(name="c", shape="cylinder", pos=(0, 0, 0.2), radius=0.1, length=0.4)
    assert np.allclose(np.ptp(report_figures.obstacle_outline(cyl), axis=0), [0.2, 0.2], atol=1e-3)
    sole = report_figures.sole_corners(1.0, 0.0, math.pi / 2)
    assert np.allclose(sole.min(axis=0), [0.94, -0.08]) and np.allclose(
        sole.max(axis=0), [1.06, 0.18]
    )


def _args(argv):
    parser = argparse.ArgumentParser()
    report.add_report_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["report", *argv])


def test_bad_input_is_a_usage_error(tmp_path):
    with pytest.raises(SceneError):
        report.cmd_report(_args(["no_such_scene", "--out", str(tmp_path / "r")]))
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    with pytest.raises(UsageError, match="folder"):
        report.cmd_report(_args(["flat", "--out", str(a_file)]))


TINY_SCENE = """
description = "two explicit steps over a low bar"
seed = 0
[start]
pose = [0.0, 0.0, 0.0]
[goal]
pose = [0.38, 0.0, 0.0]
velocity = 0.375
[[obstacles]]
name = "bar"
shape = "box"
size = [0.04, 0.6, 0.03]
pos = [0.23, 0.0, 0.015]
[[footsteps]]
foot = "left"
pose = [0.38, 0.095, 0.0]
[[footsteps]]
foot = "right"
pose = [0.38, -0.095, 0.0]
"""


@pytest.mark.episode
def test_cmd_report_end_to_end_tiny_scene(tmp_path, capsys):
    scene_file = tmp_path / "tiny.toml"
    scene_file.write_text(TINY_SCENE)
    out = tmp_path / "report"
    args = _args(
        [str(scene_file), "--out", str(out), "--deterministic", "--max-integrations", "10"]
    )
    assert report.cmd_report(args) == 0
    for name in PNGS:
        _check_png(out / name)
    for variant in ("n7", "n3", "heuristic"):
        assert (out / variant / "summary.json").is_file()
    rep = json.loads((out / "report.json").read_text())
    n3 = json.loads((out / "n3" / "summary.json").read_text())
    assert rep["episodes"]["n3"]["summary"] == str(out / "n3" / "summary.json")
    table = (out / "fig10_table.md").read_text()
    rows = [ln for ln in table.splitlines() if ln.startswith("| ") and ln[2].isdigit()]
    assert len(rows) == len(n3["steps"]) == 2
    assert ("FELL" in table) == bool(n3["fell"])
    assert "Mean V_opt/V_ref" in table
    assert "mean V_opt/V_ref" in capsys.readouterr().out
