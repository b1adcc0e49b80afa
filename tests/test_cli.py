"""The `lola` command as a user runs it: a subprocess, exit codes, one-line errors."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from scenes import list_scenes
from scenes.exceptions import LolaError
from scripts import cli

ROOT = Path(__file__).resolve().parent.parent


def lola(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "scripts.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_help_lists_commands():
    r = lola("--help")
    assert r.returncode == 0
    for command in ("list", "show"):
        assert command in r.stdout


def test_list_prints_one_line_per_scene():
    r = lola("list")
    assert r.returncode == 0
    lines = r.stdout.strip().splitlines()
    assert len(lines) == len(list_scenes())
    assert any(line.startswith("paper_experiment") for line in lines)


def test_show_renders_robot_and_obstacles(tmp_path):
    out = tmp_path / "x.png"
    r = lola(
        "show",
        "scenes/paper_experiment.toml",
        "--out",
        str(out),
        "--width",
        "320",
        "--height",
        "240",
    )
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(out))
    assert img.shape == (240, 320, 3)
    # obstacles are orange, the robot light grey: both must be visible
    orange = (img[..., 0] > 180) & (img[..., 1] > 80) & (img[..., 1] < 170) & (img[..., 2] < 90)
    grey = (img[..., 0] > 170) & (np.abs(img[..., 0].astype(int) - img[..., 2]) < 25)
    assert orange.sum() > 100 and grey.sum() > 100


def test_show_writes_outputs_scene_png_with_the_plan_unless_told_not_to(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}  # this checkout's code, from another folder
    size = ["--width", "320", "--height", "240"]
    runs = {}
    for flag in ([], ["--no-plan"]):
        cwd = tmp_path / ("plain" if flag else "planned")
        cwd.mkdir()
        r = subprocess.run(
            [sys.executable, "-m", "scripts.cli", "show", "flat", *size, *flag],
            capture_output=True, text=True, cwd=cwd, env=env, timeout=300,
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert [p.relative_to(cwd).as_posix() for p in cwd.rglob("*.png")] == ["outputs/flat.png"]
        runs[bool(flag)] = (r.stdout, np.asarray(Image.open(cwd / "outputs" / "flat.png")))
    (planned_out, planned), (plain_out, plain) = runs[False], runs[True]
    assert "planned footsteps (goal" in planned_out and "no plan" in plain_out
    assert left_foothold_pixels(planned).sum() > 100 and not left_foothold_pixels(plain).any()


def left_foothold_pixels(image: np.ndarray) -> np.ndarray:
    """The blue of the left footholds drawn by `lola show` (lit or in shade)."""
    r, g, b = (image[..., k].astype(int) for k in range(3))
    return (b > 170) & (r < 110) & (b - g > 60)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["show", "no_such_scene", "--out", "x.png"], "available"),
        (["show", "flat", "--out", "x.png", "--camera", "nope"], "available cameras"),
        (["show", "flat", "--out", "x.png", "--width", "5000"], "outside"),
        (["show", "flat", "--out", "x.png", "--width", "-3"], "positive"),
        (["show", "flat", "--out", "x.jpg"], ".png"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, needle):
    r = lola(*[a if a != "x.png" else str(tmp_path / "x.png") for a in args])
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert needle in r.stderr
    assert not (tmp_path / "x.png").exists()


def test_malformed_scene_file_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[start]\npose = [0, 0]\n[goal]\npose = [1, 0, 0]\nvelocity = 0.3\n")
    r = lola("show", str(bad), "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "start.pose" in r.stderr


@pytest.mark.parametrize(
    "args, needle",
    [
        (["run", "no_such_scene"], "available scene names"),
        (["run", "flat", "--budget", "0"], "positive"),
        (["report", "no_such_scene", "--out", "OUT"], "available scene names"),
        (["suite", "flat", "--modes", "bogus", "--out", "OUT"], "valid modes"),
        (["bench", "--scene", "no_such_scene"], "available scene names"),
        (["generate", "--seed", "-1", "--out", "OUT"], ">= 0"),
    ],
)
def test_every_command_answers_bad_input_with_one_line_and_exit_2(tmp_path, args, needle):
    r = lola(*[str(tmp_path / "out") if a == "OUT" else a for a in args])
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert needle in r.stderr
    assert not (tmp_path / "out").exists()


def test_run_answers_an_output_folder_it_cannot_make_with_one_line(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    r = lola("run", "flat", "--out", str(blocker / "out"), "--time-limit", "0.01", "--quiet")
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"lola: error: --out {blocker / 'out'}: cannot write there ({blocker} is not a "
        "folder); give a folder you can write to, e.g. outputs/<scene> (the default)"
    ]


class _PlanningProblem(LolaError):
    """Stands for the errors other packages put under the base error (planning etc.)."""


def test_main_answers_any_project_error_with_one_line(monkeypatch, capsys):
    def fail(args):
        raise _PlanningProblem("goal [4, 0, 0] lies inside obstacle 'wall'; move the goal")

    monkeypatch.setattr(cli, "cmd_list", fail)
    assert cli.main(["list"]) == 2
    captured = capsys.readouterr()
    assert captured.err == (
        "lola: error: goal [4, 0, 0] lies inside obstacle 'wall'; move the goal\n"
    )
    assert captured.out == ""


@pytest.mark.parametrize("error", [ValueError, RuntimeError, KeyError])
def test_main_lets_other_exceptions_through_as_bugs(monkeypatch, error):
    def fail(args):
        raise error("a bug, not bad input")

    monkeypatch.setattr(cli, "cmd_list", fail)
    with pytest.raises(error, match="a bug"):
        cli.main(["list"])


QUICK_COMMANDS = [
    ["list"],
    ["--help"],
    ["--version"],
    *[
        [name, "--help"]
        for name in ("list", "show", "run", "validate", "view", "report", "bench", "suite",
                     "generate")
    ],  # fmt: skip
    ["validate", "flat", "clutter", "paper_experiment"],
    ["show", "flat", "--out", "OUT/flat.png", "--width", "64", "--height", "48"],
    ["generate", "--seed", "5", "--difficulty", "easy", "--count", "1", "--out", "OUT"],
]


@pytest.mark.parametrize("command", QUICK_COMMANDS, ids=" ".join)
def test_a_closed_pipe_ends_a_command_quietly(command, tmp_path):
    """`lola list | head`: the reader goes away before the command writes; no traceback,
    exit code 141 (128 + SIGPIPE) when a write failed, 0 if everything was written. Every
    command that ends quickly (the long ones print through the same `main`)."""
    command = [a.replace("OUT", str(tmp_path / "out")) for a in command]
    proc = subprocess.Popen(
        [sys.executable, "-m", "scripts.cli", *command],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
    )
    proc.stdout.close()  # before the command has imported what it needs and printed
    _, err = proc.communicate(timeout=120)
    assert b"Traceback" not in err and b"BrokenPipeError" not in err, err.decode()
    assert proc.returncode in (0, cli.CLOSED_PIPE_EXIT)


def test_version_is_the_installed_package_version(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as stop:
        cli.main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"lola {version('lola')}"


def test_list_counts_obstacles_in_words(capsys):
    assert cli.main(["list"]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()}
    assert " 1 obstacle " in lines["bar_step_over"]  # one obstacle, not "1 obstacles"
    assert " 0 obstacles " in lines["flat"]
