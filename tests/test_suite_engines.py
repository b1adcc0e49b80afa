"""`lola suite` past one process: the engines give the same episodes, a worker that dies is
retried once then an error row, --resume skips exact matches only, Ctrl-C leaves a valid
partial suite, --grid changes the episodes' options, bad input is one line and exit 2.

The Ray tests share one local Ray instance of 2 CPUs (`ray_instance` in conftest.py) and
skip when Ray (the [cluster] extra) is not installed.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from scripts import suite, suite_episode, suite_grid
from scripts.cli import main
from scripts.compare_summaries import without_wall_clock
from scripts.exceptions import UsageError
from scripts.suite_engines import ray_task_name
from scripts.suite_grid import parse_grid

ROOT = Path(__file__).resolve().parent.parent
#: A scene outside scenes/: a box and the rock mesh, named relative to the scene file.
_OUTSIDE = """
description = "a box and a mesh rock beside the path, outside scenes/"
seed = 2
[start]
pose = [0.0, 0.0, 0.0]
[goal]
pose = [2.0, 0.0, 0.0]
velocity = 0.3
[[obstacles]]
name = "crate"
shape = "box"
size = [0.3, 0.3, 0.3]
pos = [0.8, 0.45, 0.15]
[[obstacles]]
name = "rock"
shape = "mesh"
file = "stones/rock.stl"
pos = [1.3, -0.5, 0.0]
"""


def summaries(out: Path) -> dict[str, str]:
    """Every episode's summary.json under `out`, without the wall-clock fields, as text."""
    return {
        str(p.relative_to(out)): json.dumps(without_wall_clock(json.loads(p.read_text())), indent=2)
        for p in sorted(out.glob("*/*/seed*/summary.json"))
    }


def test_local_and_ray_give_the_same_summaries(tmp_path, ray_instance):
    """--deterministic: every summary.json the same byte for byte between the engines, apart
    from the wall-clock fields; A*-planned courses (clutter with its mesh, a scene outside
    scenes/ with a mesh beside it), both modes."""
    (tmp_path / "stones").mkdir()
    shutil.copy(ROOT / "scenes" / "meshes" / "rock.stl", tmp_path / "stones" / "rock.stl")
    outside = tmp_path / "outside.toml"
    outside.write_text(_OUTSIDE)
    scenes = ["clutter", str(outside)]
    got = {}
    for engine in ("local", "ray"):
        out = tmp_path / engine
        content = suite.run_suite(
            scenes, out, workers=2, deterministic=True, progress=False, engine=engine,
            time_limit_s=2.5,
        )  # fmt: skip
        assert all("error" not in e for e in content["episodes"]), content["episodes"]
        assert content["options"]["engine"] == engine
        got[engine] = summaries(out)
        assert len(list((out / "episodes").glob("*.json"))) == 4
    assert sorted(got["local"]) == sorted(got["ray"])
    assert len(got["local"]) == 4  # 2 scenes x 2 modes
    for name, text in got["local"].items():
        assert text == got["ray"][name], name
        assert json.loads(text)["steps"], name  # the episodes walked
    # the episodes are A*-planned around the obstacles, the mesh among them
    clutter = json.loads(got["local"]["clutter/optimized/seed0/summary.json"])
    assert "rock" in clutter["metrics"]["min_clearance_m"]
    assert "rock" in json.loads(got["local"]["outside/heuristic/seed2/summary.json"])["metrics"][
        "min_clearance_m"
    ]


def tiny_scenes(tmp_path, steps_in_place_toml, names):
    paths = []
    for name in names:
        path = tmp_path / f"{name}.toml"
        path.write_text(steps_in_place_toml(0))
        paths.append(str(path))
    return paths


def test_a_local_worker_that_dies_is_retried_once_then_an_error_row(
    tmp_path, steps_in_place_toml
):
    """The local pool: the worker of `doomed` is killed in both attempts (an error row), the
    worker of `once` in its first only (retried, finished); the suite goes on."""
    paths = tiny_scenes(tmp_path, steps_in_place_toml, ["doomed", "once", "fine"])
    started: list[tuple[str, int]] = []

    def on_start(index, job, attempt, pid):
        started.append((job.scene, attempt))
        if job.scene == "doomed" or (job.scene == "once" and attempt == 1):
            os.kill(pid, signal.SIGKILL)  # the worker holds the episode: it dies with it

    out = tmp_path / "out"
    content = suite.run_suite(
        paths, out, modes=("heuristic",), workers=2, progress=False, on_start=on_start
    )
    assert sorted(started) == [("doomed", 1), ("doomed", 2), ("fine", 1), ("once", 1), ("once", 2)]
    episodes = {e["scene"]: e for e in content["episodes"]}
    assert episodes["doomed"]["error"].startswith("WorkerDied: the worker process died")
    assert "SIGKILL" in episodes["doomed"]["error"] and "2 attempts" in episodes["doomed"]["error"]
    assert episodes["once"]["ok"] and episodes["fine"]["ok"]
    stored = json.loads((out / "episodes" / "doomed__heuristic__0.json").read_text())
    assert stored["record"]["error"] == episodes["doomed"]["error"]
    assert "summary" in json.loads((out / "episodes" / "once__heuristic__0.json").read_text())[
        "record"
    ]
    assert "WorkerDied" in (out / "suite.md").read_text()


def _ray_worker_pids(prefix: str) -> list[int]:
    """The processes whose title starts with ``ray::<prefix>`` (a Ray worker running it)."""
    pids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                cmdline = Path(f"/proc/{entry}/cmdline").read_bytes()
            except OSError:
                continue
            if cmdline.startswith(f"ray::{prefix}".encode()):
                pids.append(int(entry))
    return pids


def test_a_ray_worker_that_dies_is_retried_once_then_an_error_row(
    tmp_path, steps_in_place_toml, ray_instance
):
    """Ray (max_retries=1): the worker running `doomed` is killed each time it appears (twice:
    one retry, then an error row), the one running `once` the first time only."""
    paths = tiny_scenes(tmp_path, steps_in_place_toml, ["doomed", "once", "fine"])
    out = tmp_path / "out"
    result: dict = {}
    runner = threading.Thread(
        target=lambda: result.update(
            content=suite.run_suite(paths, out, modes=("heuristic",), progress=False, engine="ray")
        )
    )
    killed: dict[str, list[int]] = {"doomed": [], "once": []}
    runner.start()
    deadline = time.monotonic() + 240
    while runner.is_alive() and time.monotonic() < deadline:
        for scene in killed:
            if scene == "once" and killed["once"]:
                continue
            prefix = ray_task_name(suite.EpisodeJob(scene, "", "heuristic", 0, ""))
            for pid in _ray_worker_pids(prefix):
                if pid not in killed[scene]:
                    os.kill(pid, signal.SIGKILL)
                    killed[scene].append(pid)
        time.sleep(0.02)
    runner.join(timeout=5)
    assert not runner.is_alive(), "the Ray suite did not finish"
    assert len(killed["doomed"]) == 2, killed  # the first attempt and one retry
    assert len(killed["once"]) == 1, killed
    episodes = {e["scene"]: e for e in result["content"]["episodes"]}
    assert "WorkerCrashedError" in episodes["doomed"]["error"], episodes["doomed"]
    assert episodes["once"]["ok"] and episodes["fine"]["ok"]


def test_resume_skips_exact_matches_only(tmp_path, steps_in_place_toml, capsys):
    a, b = tiny_scenes(tmp_path, steps_in_place_toml, ["a", "b"])
    out = tmp_path / "out"
    argv = ["suite", a, b, "--modes", "heuristic", "--time-limit", "1", "--quiet"]
    argv += ["--out", str(out)]
    assert main(argv) == 0
    files = sorted((out / "episodes").glob("*.json"))
    assert [f.name for f in files] == ["a__heuristic__0.json", "b__heuristic__0.json"]
    stamps = {f: f.stat().st_mtime_ns for f in files}
    stored = json.loads(files[0].read_text())
    assert stored["key"]["options"]["time_limit_s"] == 1.0
    assert len(stored["key"]["scene_sha256"]) == 64 and stored["key"]["commit"]
    assert stored["record"]["summary"]["stop_reason"] == "time_limit"
    capsys.readouterr()

    def resumed(*extra):
        assert main([*argv, "--resume", *extra]) == 0
        return capsys.readouterr().out

    assert "resume: skipped 2 episode(s), ran 0" in resumed()
    assert {f: f.stat().st_mtime_ns for f in files} == stamps  # nothing rewritten
    content = json.loads((out / "suite.json").read_text())
    assert content["totals"]["heuristic"]["episodes"] == 2  # the table has both

    Path(b).write_text(Path(b).read_text() + "# an edit: another hash\n")
    assert "resume: skipped 1 episode(s), ran 1" in resumed()
    stored = json.loads(files[0].read_text())
    stored["key"]["commit"] = "0" * 40
    files[0].write_text(json.dumps(stored))
    assert "resume: skipped 1 episode(s), ran 1" in resumed()  # another commit
    assert "resume: skipped 0 episode(s), ran 2" in resumed("--time-limit", "1.5")


def test_resume_runs_again_when_a_mesh_the_scene_names_changed(tmp_path, capsys):
    """The key holds the hash of every mesh file a scene names, not only the scene file's."""
    import trimesh

    (tmp_path / "stones").mkdir()
    mesh = tmp_path / "stones" / "rock.stl"
    shutil.copy(ROOT / "scenes" / "meshes" / "rock.stl", mesh)
    scene = tmp_path / "outside.toml"
    scene.write_text(_OUTSIDE)
    argv = ["suite", str(scene), "--modes", "heuristic", "--time-limit", "0.3", "--quiet"]
    argv += ["--out", str(tmp_path / "out")]
    assert main(argv) == 0
    stored = json.loads((tmp_path / "out" / "episodes" / "outside__heuristic__2.json").read_text())
    assert list(stored["key"]["mesh_sha256"]) == ["stones/rock.stl"]  # where the scene is
    capsys.readouterr()
    assert main([*argv, "--resume"]) == 0
    assert "resume: skipped 1 episode(s), ran 0" in capsys.readouterr().out
    trimesh.load(mesh).apply_scale(0.9).export(mesh)  # the same scene file, a smaller rock
    assert main([*argv, "--resume"]) == 0
    assert "resume: skipped 0 episode(s), ran 1" in capsys.readouterr().out


def git_checkout(folder: Path) -> Path:
    """A git checkout with one committed file, ``a.py``."""
    folder.mkdir()

    def git(*args):
        subprocess.run(["git", *args], cwd=folder, check=True, capture_output=True)

    git("init", "-q")
    (folder / "a.py").write_text("x = 1\n")
    (folder / ".gitignore").write_text("outputs/\n")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "one")
    return folder


def test_the_commit_of_the_key_tells_uncommitted_states_apart(tmp_path):
    root = git_checkout(tmp_path / "repo")
    clean = suite_episode.project_commit(root)
    assert len(clean) == 40 and "+" not in clean
    (root / "outputs").mkdir()
    (root / "outputs" / "result.json").write_text("{}")  # ignored: still clean
    assert suite_episode.project_commit(root) == clean
    (root / "a.py").write_text("x = 2\n")
    two = suite_episode.project_commit(root)
    (root / "a.py").write_text("x = 3\n")
    three = suite_episode.project_commit(root)
    assert two.startswith(clean + "+dirty.") and three.startswith(clean + "+dirty.")
    assert two != three  # two different edits: two keys
    (root / "b.py").write_text("y = 1\n")  # an untracked source counts too
    four = suite_episode.project_commit(root)
    assert four not in (two, three)
    (root / "notes.md").write_text("not a source")  # neither results nor notes
    (root / "suite").mkdir()
    (root / "suite" / "episode.py").write_text("the suite's own output")
    assert suite_episode.project_commit(root, exclude=root / "suite") == four
    assert suite_episode.project_commit(root) != four  # unless it is not excluded
    assert suite_episode.project_commit(tmp_path) == "unknown"  # no checkout


def _default_sigint():
    # a pytest started in the background by a non-interactive shell passes SIGINT on
    # ignored, and Python then leaves it ignored: give the child the default, as a user's
    # terminal would (as tests/test_run_progress.py does)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("engine", ["local", "ray"])
def test_ctrl_c_leaves_a_valid_partial_suite_and_resume_runs_the_rest(
    engine, tmp_path, steps_in_place_toml, request
):
    """`lola suite` in its own process, SIGINT after the first episode file: exit 130, a
    valid partial suite.json and suite.md; then (local engine) --resume runs the rest."""
    if engine == "ray":
        request.getfixturevalue("ray_instance")  # skips without Ray
    paths = tiny_scenes(tmp_path, steps_in_place_toml, ["p", "q", "r", "s"])
    out = tmp_path / "out"
    command = [sys.executable, "-m", "scripts.cli", "suite", *paths, "--workers", "2"]
    command += ["--quiet", "--out", str(out), "--engine", engine]
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.Popen(
        command, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=_default_sigint,
    )  # fmt: skip
    try:  # a failed assertion or a timeout must not leave the suite (and Ray) running
        deadline = time.monotonic() + 180
        while not list(out.glob("episodes/*.json")) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, (stdout, stderr)
    assert "interrupted" in stderr and "Traceback" not in stderr, stderr
    content = json.loads((out / "suite.json").read_text())
    assert content["options"]["interrupted"] is True
    finished = len(list(out.glob("episodes/*.json")))
    assert 1 <= len(content["episodes"]) == finished < 8
    assert "Interrupted (Ctrl-C)" in (out / "suite.md").read_text()
    if engine == "ray":
        return  # resuming is the same code for both engines: once is enough for CI's time

    resumed = subprocess.run(
        [*command, "--resume"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
    )
    assert resumed.returncode == 0, resumed.stderr
    assert f"resume: skipped {finished} episode(s), ran {8 - finished}" in resumed.stdout
    content = json.loads((out / "suite.json").read_text())
    assert content["options"]["interrupted"] is False and len(content["episodes"]) == 8
    assert all(e["ok"] for e in content["episodes"])


def test_the_grid_sets_the_episodes_options(tmp_path, steps_in_place_toml):
    (path,) = tiny_scenes(tmp_path, steps_in_place_toml, ["tiny"])
    out = tmp_path / "out"
    argv = ["suite", path, "--modes", "optimized", "--time-limit", "1.5", "--quiet"]
    argv += ["--grid", "stabilizer=on,off", "--grid", "budget=0.3,0.45", "--out", str(out)]
    assert main(argv) == 0
    content = json.loads((out / "suite.json").read_text())
    names = [
        "optimized,stabilizer=on,budget=0.3",
        "optimized,stabilizer=on,budget=0.45",
        "optimized,stabilizer=off,budget=0.3",
        "optimized,stabilizer=off,budget=0.45",
    ]
    assert list(content["totals"]) == names
    assert [e["combination"] for e in content["episodes"]] == names
    for e in content["episodes"]:
        stored = json.loads((out / "episodes" / f"tiny__{e['combination']}__0.json").read_text())
        summary = stored["record"]["summary"]
        assert summary["stabilizer"] is (e["grid"]["stabilizer"] == "on")
        walking = [s for s in summary["steps"] if not s.get("standing")]
        assert walking and all(s["budget_s"] == e["grid"]["budget"] for s in walking)
        assert stored["key"]["options"]["grid"] == e["grid"]
        assert (out / "tiny" / e["combination"] / "seed0" / "summary.json").is_file()
    md = (out / "suite.md").read_text()
    assert md.index("| tiny | optimized,stabilizer=on,budget=0.3 |") < md.index(
        "| tiny | optimized,stabilizer=off,budget=0.45 |"
    )


def test_grid_values_never_share_a_name():
    grid = parse_grid(["budget=0.1234567,0.1234568,0.5,2"], False)
    names = [suite.combination_name("optimized", c) for c in suite_grid.combinations(grid)]
    assert names == [
        "optimized,budget=0.1234567",
        "optimized,budget=0.1234568",
        "optimized,budget=0.5",
        "optimized,budget=2",
    ]


def test_the_heuristic_mode_is_not_crossed_with_the_optimizers_keys(tmp_path, steps_in_place_toml):
    (path,) = tiny_scenes(tmp_path, steps_in_place_toml, ["tiny"])
    grid = parse_grid(["params=n3,n7", "gradient=fd,analytic", "budget=0.3,0.4"], False)
    jobs, errors, _ = suite.plan_jobs([path], suite.MODES, None, tmp_path, False, False, grid)
    names = [j.combination for j in jobs]
    assert not errors and len(names) == len(set(names)) == 2 + 8
    assert names[:2] == ["heuristic,budget=0.3", "heuristic,budget=0.4"]
    assert "optimized,params=n7,gradient=analytic,budget=0.4" in names


def test_the_grid_reaches_the_optimizer_config():
    config = suite.optimizer_config(
        "optimized", False, (("params", "n7"), ("gradient", "analytic"), ("budget", 0.2))
    )
    assert (config.parameterization, config.gradient, config.budget_s) == ("n7", "analytic", 0.2)
    assert config.optimize and not suite.optimizer_config("heuristic", False).optimize


def test_over_budget_episodes_are_flagged():
    steps = [
        {"plan_time_s": 2.0, "step_time_s": 0.8, "standing": True},  # the first plan
        {"plan_time_s": 0.25, "step_time_s": 0.8},
    ]
    summary = {"steps": steps}
    assert suite.over_budget(summary, None) == (0.25, False)
    assert suite.over_budget(summary, 0.2) == (0.25, True)
    records = [
        {"scene": "a", "mode": "optimized", "combination": f"optimized,budget={b}",
         "grid": {"budget": b}, "seed": 0, "summary": summary}
        for b in (0.2, 0.3)
    ]  # fmt: skip
    rows = suite.aggregate(records)["rows"]
    assert [r["over_budget_seeds"] for r in rows] == [[0], []]
    assert "| **1** (seed 0) |" in suite.suite_markdown(suite.aggregate(records))


@pytest.mark.parametrize(
    ("items", "deterministic", "message"),
    [
        (["speed=1,2"], False, "unknown key 'speed'; valid keys: params, gradient, budget"),
        (["params=n3,n9"], False, "unknown value 'n9'; valid values: n3, n7"),
        (["budget=0.2,-1"], False, "expected positive numbers of seconds"),
        (["budget=0.2"], True, "does not go with --deterministic"),
        (["params"], False, "expected KEY=V1,V2"),
        (["params="], False, "no values"),
        (["params=n3", "params=n7"], False, "given twice"),
        (["stabilizer=on,on"], False, "given twice"),
    ],
)
def test_bad_grids_are_usage_errors(items, deterministic, message):
    with pytest.raises(UsageError, match=message):
        parse_grid(items, deterministic)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--grid", "speed=1"], "unknown key 'speed'; valid keys"),
        (["--grid", "budget=0.2", "--deterministic"], "does not go with --deterministic"),
        (["--address", "127.0.0.1:6379"], "--address goes with --engine ray"),
        (["--engine", "ray", "--address", "x:1", "--workers", "2"], "--workers does not go"),
        (["--engine", "spark"], "invalid choice: 'spark'"),
    ],
)
def test_bad_suite_options_are_one_line_and_exit_2(argv, message, capsys, tmp_path):
    try:
        code = main(["suite", "flat", "--out", str(tmp_path), *argv])
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "Traceback" not in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "suite.json").exists()


@pytest.mark.parametrize("kind", ["file", "read-only"])
def test_an_out_that_cannot_be_written_is_one_line_and_exit_2(kind, tmp_path, capsys):
    out = tmp_path / "out"
    if kind == "file":
        out.write_text("not a folder")
    else:
        out.mkdir()
        out.chmod(0o500)
        if os.access(out, os.W_OK):  # root writes anyway: a file under it stands in
            out.chmod(0o700)
            out = out / "file"
            out.write_text("")
    try:
        assert main(["suite", "flat", "--out", str(out / "suite"), "--quiet"]) == 2
    finally:
        (tmp_path / "out").chmod(0o700)
    err = capsys.readouterr().err.strip()
    assert "cannot write there" in err and "outputs/suite" in err, err
    assert "Traceback" not in err and len(err.splitlines()) == 1


def test_a_ray_suite_without_workers_records_the_instances_cpus(
    tmp_path, steps_in_place_toml, ray_instance
):
    """suite.json's ``workers`` is what ran at once: the Ray instance's 2 CPUs."""
    (path,) = tiny_scenes(tmp_path, steps_in_place_toml, ["tiny"])
    content = suite.run_suite(
        [path], tmp_path / "out", modes=("heuristic",), progress=False, engine="ray",
        time_limit_s=0.3,
    )  # fmt: skip
    assert content["options"]["workers"] == 2 and "error" not in content["episodes"][0]


def test_engine_ray_without_ray_names_the_extra(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    assert main(["suite", "flat", "--engine", "ray", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "needs Ray" in err and "pip install -e '.[cluster]'" in err and "--engine local" in err
    assert len(err.splitlines()) == 1
