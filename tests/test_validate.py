"""`lola validate`: one line per scene, the checks `lola run` makes before its first tick."""

from pathlib import Path

from scene_texts import FLAT

from scenes import list_scenes
from scripts import cli

RUN_ARGS = ["--time-limit", "0.01", "--no-optimize", "--deterministic", "--quiet"]



def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_every_shipped_scene_is_ok(capsys):
    names = [p.stem for p in list_scenes()]
    assert cli.main(["validate", *names]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"ok  {p.stem} ({p})" for p in list_scenes()]


def test_one_line_per_file_in_order_and_exit_2_if_any_is_bad(tmp_path, capsys):
    good = _write(tmp_path, "good.toml", FLAT)
    bad = _write(tmp_path, "bad.toml", FLAT.replace("0.3", "-0.3"))
    assert cli.main(["validate", str(bad), str(good), "no_such_scene"]) == 2
    captured = capsys.readouterr()
    assert captured.err == ""
    lines = captured.out.splitlines()
    assert lines[0] == f"bad {bad}: goal.velocity: must be > 0 m/s and <= 2 m/s, got -0.3"
    assert lines[1] == f"ok  good ({good})"
    assert lines[2].startswith("bad no_such_scene: 'no_such_scene' is neither an existing file")
    assert "available scene names: [" in lines[2] and "'flat'" in lines[2]
    assert len(lines) == 3


def _steps(first: str, second: str) -> str:
    return FLAT + "".join(
        f'[[footsteps]]\nfoot = "{foot}"\npose = [{0.3 * (i + 1)}, {y}, 0.0]\n'
        for i, (foot, y) in enumerate(((first, 0.095), (second, -0.095)))
    )


def test_explicit_footsteps_that_start_with_the_other_foot_are_bad_as_run_finds(tmp_path, capsys):
    """The first plan's check, made before it: validate and run give the same line."""
    path = _write(tmp_path, "steps.toml", _steps("right", "left"))
    assert cli.main(["validate", str(path)]) == 2
    line = capsys.readouterr().out.strip()
    problem = "footsteps[0] is for the right foot, but the first step must use the swing foot"
    assert line.startswith(f"bad {path}: {problem} (left)")
    assert cli.main(["run", str(path), *RUN_ARGS, "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.strip() == f"lola: error: {line.removeprefix(f'bad {path}: ')}"


def test_explicit_footsteps_that_do_not_alternate_are_bad(tmp_path, capsys):
    path = _write(tmp_path, "steps.toml", _steps("left", "left"))
    assert cli.main(["validate", str(path)]) == 2
    assert "explicit footsteps must alternate between left and right" in capsys.readouterr().out


def test_a_scene_mujoco_cannot_compile_is_bad(tmp_path, capsys):
    path = _write(tmp_path, "nul.toml", 'name = "a\\u0001b"\n' + FLAT)
    assert cli.main(["validate", str(path)]) == 2
    assert capsys.readouterr().out.startswith(f"bad {path}: MuJoCo cannot compile the scene: ")


def test_validate_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = _write(tmp_path, "flat.toml", FLAT)
    assert cli.main(["validate", str(path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flat.toml"]


def test_a_course_larger_than_the_astar_map_is_bad_as_run_finds(tmp_path, capsys):
    """A 2 km course asked the A* planner for a 75 GB obstacle map (a MemoryError
    traceback after a minute); found while fuzzing `lola validate` (tests/test_validate_fuzz.py)."""
    box = '[[obstacles]]\nshape = "box"\nsize = [0.1, 1, 0.1]\npos = [2, 0, 0.05]\n'
    wide = FLAT.replace("[4.0, 0.0, 0.0]", "[4.0, 51.0, 0.0]") + box
    path = _write(tmp_path, "wide.toml", wide)
    assert cli.main(["validate", str(path)]) == 2
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"bad {path}: the course is 4 m x 51 m (the box around the start,")
    assert "the A* footstep planner maps at most 50 m x 50 m" in line
    assert cli.main(["run", str(path), *RUN_ARGS, "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.strip() == f"lola: error: {line.removeprefix(f'bad {path}: ')}"
    assert not (tmp_path / "out").exists()
    # without obstacles the free-space planner walks it: nothing to map
    path = _write(tmp_path, "wide_free.toml", FLAT.replace("[4.0, 0.0, 0.0]", "[4.0, 51.0, 0.0]"))
    assert cli.main(["validate", str(path)]) == 0
