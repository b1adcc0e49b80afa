"""scripts/compare_summaries.py: the verdict on two runs' deterministic summaries."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from scripts.compare_summaries import (
    WALL_CLOCK_FIELDS,
    ci_courses,
    compare_directories,
    without_wall_clock,
)

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "compare_summaries.py"


def summary(**changes) -> dict:
    """A small summary.json with every wall-clock field present."""
    s = {
        "scene": "bar",
        "reached_goal": True,
        "steps": [
            {
                "index": 0,
                "plan_time_s": 0.8,
                "predict_time_s": 0.04,
                "params_opt": {"dz": 0.03, "dy": 0.0, "H": 0.88},
            },
            {
                "index": 1,
                "plan_time_s": 0.7,
                "predict_time_s": 0.05,
                "params_opt": {"dz": 0.12, "dy": 0.01, "H": 0.87},
            },
        ],
        "sim_time_s": 5.0,
        "wall_time_s": 4.7,
        "metrics": {
            "real_time_factor": 1.06,
            "tick_us_median": 238.3,
            "budget_overruns": 0,
            "com_rms_error_m": 0.018,
        },
    }
    s.update(changes)
    return s


def write(directory: Path, scene: str, s: dict) -> None:
    (directory / scene).mkdir(parents=True, exist_ok=True)
    (directory / scene / "summary.json").write_text(json.dumps(s))


def compare(*args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True, timeout=600
    )


def test_wall_clock_fields_are_removed_everywhere():
    s = without_wall_clock(summary())
    assert "wall_time_s" not in s
    assert all("plan_time_s" not in st and "predict_time_s" not in st for st in s["steps"])
    assert s["metrics"] == {"com_rms_error_m": 0.018}
    assert s["sim_time_s"] == 5.0 and s["steps"][1]["params_opt"]["dz"] == 0.12
    assert len(WALL_CLOCK_FIELDS) == 6


def test_identical_apart_from_wall_clock_exit_0(tmp_path):
    other = summary(
        wall_time_s=99.0,
        metrics={"real_time_factor": 0.2, "tick_us_median": 900.0, "com_rms_error_m": 0.018},
    )
    other["steps"][0]["plan_time_s"] = 3.0
    other["steps"][1]["predict_time_s"] = 1.0
    write(tmp_path / "a", "bar", summary())
    write(tmp_path / "b", "bar", other)
    write(tmp_path / "a", "flat", summary(scene="flat"))
    write(tmp_path / "b", "flat", summary(scene="flat"))
    r = compare(tmp_path / "a", tmp_path / "b")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == ["bar: identical", "flat: identical"]


def test_changed_parameter_exit_1_names_the_key(tmp_path):
    changed = summary()
    changed["steps"][1]["params_opt"]["dy"] = 0.011
    write(tmp_path / "a", "bar", summary())
    write(tmp_path / "b", "bar", changed)
    write(tmp_path / "a", "flat", summary())
    write(tmp_path / "b", "flat", summary())
    r = compare(tmp_path / "a", tmp_path / "b")
    assert r.returncode == 1
    lines = r.stdout.splitlines()
    assert lines[0] == "bar: 1 difference: steps[1].params_opt.dy: 0.01 != 0.011"
    assert lines[1] == "flat: identical"


def test_ignored_fields_are_left_out_and_only_they(tmp_path):
    added = summary()
    for step in added["steps"]:
        step["standing"] = False
    write(tmp_path / "a", "bar", summary())
    write(tmp_path / "b", "bar", added)
    assert compare(tmp_path / "a", tmp_path / "b").returncode == 1
    r = compare(tmp_path / "a", tmp_path / "b", "--ignore", "steps[].standing")
    assert (r.returncode, r.stdout.strip()) == (0, "bar: identical")
    added["steps"][1]["params_opt"]["dy"] = 0.011
    write(tmp_path / "b", "bar", added)
    r = compare(tmp_path / "a", tmp_path / "b", "--ignore", "steps[].standing")
    assert r.returncode == 1 and "steps[1].params_opt.dy" in r.stdout


def test_missing_key_extra_step_and_missing_scene_differ(tmp_path):
    extra = summary()
    extra["steps"].append({"index": 2})
    del extra["sim_time_s"]
    write(tmp_path / "a", "bar", summary())
    write(tmp_path / "b", "bar", extra)
    write(tmp_path / "a", "flat", summary())
    ok, lines = compare_directories(tmp_path / "a", tmp_path / "b")
    assert not ok
    assert lines[0] == ("bar: 2 differences: steps (length): 2 != 3; sim_time_s: 5.0 != <missing>")
    assert lines[1] == f"flat: no summary.json in {tmp_path / 'b'}"


def test_scenes_option_compares_only_those(tmp_path):
    write(tmp_path / "a", "bar", summary())
    write(tmp_path / "b", "bar", summary())
    write(tmp_path / "a", "flat", summary())
    r = compare(tmp_path / "a", tmp_path / "b", "--scenes", "bar")
    assert r.returncode == 0 and r.stdout.splitlines() == ["bar: identical"]
    r = compare(tmp_path / "a", tmp_path / "b", "--scenes", "bar", "slalom")
    assert r.returncode == 1
    assert r.stdout.splitlines()[1].startswith("slalom: no summary.json in")


def test_float_and_int_of_equal_value_differ(tmp_path):
    write(tmp_path / "a", "bar", summary(sim_time_s=5))
    write(tmp_path / "b", "bar", summary(sim_time_s=5.0))
    ok, lines = compare_directories(tmp_path / "a", tmp_path / "b")
    assert not ok and "sim_time_s: 5 != 5.0" in lines[0]


@pytest.mark.parametrize(
    "setup, args, needle",
    [
        (None, ["a", "missing"], "is not a directory"),
        (None, ["a"], "required"),
        ("empty", ["a", "b"], "no <scene>/summary.json"),
        ("bad_json", ["a", "b"], "cannot read"),
        ("list_json", ["a", "b"], "expected a JSON object"),
        (None, ["--run", "HEAD", "no_such_commit_xyz"], "is not a commit"),
        (None, ["--run", "HEAD", "HEAD", "--jobs", "0"], "positive"),
        (None, ["a", "a", "--keep", "x"], "go with --run"),
        (None, ["a", "a", "--jobs", "2"], "go with --run"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, setup, args, needle):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    if setup in ("bad_json", "list_json"):
        write(tmp_path / "a", "bar", summary())
        (tmp_path / "b" / "bar").mkdir()
        text = "{not json" if setup == "bad_json" else "[1, 2]"
        (tmp_path / "b" / "bar" / "summary.json").write_text(text)
    paths = [str(tmp_path / a) if a in ("a", "b", "missing") else a for a in args]
    r = compare(*paths)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert needle in r.stderr
    assert r.stdout == ""


def test_ci_courses_are_read_from_the_ci_script(tmp_path):
    courses = ci_courses()
    assert "paper_simulation" in courses and "walled_in_goal" in courses
    assert all((ROOT / "scenes" / f"{c}.toml").is_file() for c in courses)
    script = tmp_path / "run"
    script.write_text("set -e\nfor scene in flat \\\n  slalom; do\n  lola run $scene\ndone\n")
    assert ci_courses(script) == ("flat", "slalom")


def test_run_mode_checks_out_and_compares_two_commits(tmp_path):
    # both sides at once: each fresh worktree compiles the numba kernels (about a minute)
    r = compare(
        "--run", "HEAD", "HEAD", "--scenes", "walled_in_goal", "--keep", tmp_path, "--jobs", 2
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.splitlines() == ["walled_in_goal: identical"]
    for side in ("a", "b"):
        assert (tmp_path / side / "walled_in_goal" / "summary.json").is_file()
    worktrees = subprocess.run(
        ["git", "worktree", "list"], cwd=ROOT, capture_output=True, text=True
    ).stdout
    assert "compare_summaries_" not in worktrees
