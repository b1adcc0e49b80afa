"""The step-over scripts' pieces: the sweep's scenes and verdicts, the filmstrip's choice of
step, and bad input (one line, exit code 2)."""

from __future__ import annotations

import tomllib

import pytest

from scenes import parse_scene
from scripts import filmstrip, prediction_agreement, step_over_sweep


def test_sweep_scenes_are_valid_and_span_the_way(tmp_path):
    text = step_over_sweep.scene_text("bar_0p10x0p17", 0.10, 0.17)
    scene = parse_scene(tomllib.loads(text), source="sweep.toml", folder=tmp_path)
    (box,) = scene.obstacles
    assert box.size == pytest.approx((0.10, 10.0, 0.17))
    assert box.pos[2] == pytest.approx(0.085)  # standing on the floor


def test_sweep_verdicts():
    ok = {"reached_goal": True, "collisions": [], "fell": False, "steps": [{"feasible_opt": True}]}
    assert step_over_sweep.clean(ok)
    assert not step_over_sweep.clean({**ok, "collisions": [{"depth_m": 0.001}]})
    assert not step_over_sweep.clean({**ok, "steps": [{"feasible_opt": False}]})
    assert not step_over_sweep.clean({**ok, "reached_goal": False})
    rows = [
        {"height_m": 0.10, "clean": True},
        {"height_m": 0.11, "clean": False},
        {"height_m": 0.12, "clean": True},
        {"height_m": 0.13, "clean": False},
    ]
    assert step_over_sweep.largest_clean(rows, "height_m") == (0.12, [0.11])
    assert step_over_sweep.largest_clean(rows[1:2], "height_m") == (None, [0.11])


def test_filmstrip_picks_the_most_pitched_step():
    summary = {
        "steps": [
            {"index": 0, "params_opt": {"pitch": 0.0}},
            {"index": 1, "params_opt": {"pitch": 0.3}},
            {"index": 2, "params_opt": {"pitch": 0.6}},
        ]
    }
    assert filmstrip.chosen_step(summary, None) == 2
    assert filmstrip.chosen_step(summary, 1) == 1
    assert "no step 7" in filmstrip.chosen_step(summary, 7)
    flat = {"steps": [{"index": 0, "params_opt": {"pitch": 0.0}}]}
    assert "no step of this episode" in filmstrip.chosen_step(flat, None)


@pytest.mark.parametrize(
    "main, argv",
    [
        (step_over_sweep.main, ["--modes", "fast"]),
        (filmstrip.main, ["no_such_scene"]),
        (prediction_agreement.main, ["no_such_scene"]),
    ],
)
def test_bad_input_is_one_line_and_exit_2(main, argv, tmp_path, capsys):
    if main is step_over_sweep.main:
        argv = [*argv, "--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")


@pytest.mark.parametrize(
    "main, argv",
    [(step_over_sweep.main, ["--jobs", "0"]), (filmstrip.main, ["--frames", "1"])],
)
def test_bad_counts_exit_2(main, argv):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
