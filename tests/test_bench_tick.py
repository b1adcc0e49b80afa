"""scripts/bench_tick.py: the controller tick of two commits, in the same run."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "bench_tick.py"


def bench(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], cwd=ROOT, capture_output=True, text=True
    )


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--against", "no_such_commit_xyz"], "is not a commit"),
        (["--against", "HEAD", "--commit", "no_such_commit_xyz"], "is not a commit"),
        (["--against", "HEAD", "--repeats", "0"], "positive"),
        (["--against", "HEAD", "--sim-time", "-1"], "positive"),
        (["--against", "HEAD", "--repeats", "1", "--scene", "no_such_scene"], "neither an"),
        (["--against", "HEAD", "--measure", "speed"], "invalid choice"),
        ([], "--against"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, needle):
    r = bench(*args)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert needle in r.stderr


def test_two_commits_alternate_and_give_medians_and_their_ratio():
    r = bench("--against", "HEAD", "--commit", "HEAD", "--repeats", "2", "--sim-time", "0.3")
    assert r.returncode == 0, r.stdout + r.stderr
    pattern = r"^\s+(\d)\s+A\s+([\d.]+)\s+B\s+([\d.]+)\s+\(sim ([\d.]+) / ([\d.]+) s\)$"
    pairs = re.findall(pattern, r.stdout, re.M)
    assert [p[0] for p in pairs] == ["1", "2"]  # the warm-up pair is not printed
    assert all(float(t) <= 0.6 for p in pairs for t in p[3:])  # --sim-time 0.3 (to a tick)
    ticks = [float(x) for p in pairs for x in p[1:3]]
    assert all(0.0 < t < 1e5 for t in ticks)
    a = sorted(ticks[0::2])
    median = re.search(r"A ([\d.]+) us, B ([\d.]+) us, ratio B / A ([\d.]+)", r.stdout)
    assert median and float(median.group(1)) == pytest.approx(sum(a) / 2, abs=0.06)
    worktrees = subprocess.run(
        ["git", "worktree", "list"], cwd=ROOT, capture_output=True, text=True
    ).stdout
    assert "bench_tick_" not in worktrees


def _stand_in_worktrees(monkeypatch):
    """scripts.bench_tick with its two worktrees stood in by the paths tree_a and tree_b
    (commit names repeated as their shas): for tests of what a measure reads and prints."""
    import contextlib

    from scripts import bench_tick

    @contextlib.contextmanager
    def trees(shas, prefix):
        yield [Path("tree_a"), Path("tree_b")]

    monkeypatch.setattr(bench_tick, "checked_out", trees)
    monkeypatch.setattr(bench_tick, "commit_sha", lambda name: name * 8)
    return bench_tick


def test_measure_astar_gives_the_median_expansion_of_two_commits(monkeypatch, capsys):
    """--measure astar alternates the first plans' median expansion (stand-ins here for the
    two worktrees; the real measurement is the next test)."""
    bench_tick = _stand_in_worktrees(monkeypatch)
    figures = {"tree_a": (800.0, [900.0, 3000.0, 700.0, 1300.0]), "tree_b": (400.0, [300.0] * 4)}
    monkeypatch.setattr(bench_tick, "astar_expansion_us", lambda tree: figures[tree.name])
    monkeypatch.setattr(bench_tick, "episode_metric", lambda *a: pytest.fail("the tick ran"))
    args = ["--against", "a", "--commit", "b", "--measure", "astar", "--repeats", "2"]
    assert bench_tick.main(args) == 0
    out = capsys.readouterr().out
    assert "median A* expansion [us] per pair" in out
    assert "   1  A   800.0  B   400.0  (first plans A 900, 3000, 700, 1300 ms, B 300" in out
    assert "median over 2: A 800.0 us, B 400.0 us, ratio B / A 0.500" in out


def test_measure_rtf_reads_the_real_time_factor_of_the_same_episode(monkeypatch, capsys):
    """--measure rtf runs the episode and reads its metrics.real_time_factor, not the tick."""
    bench_tick = _stand_in_worktrees(monkeypatch)
    keys = []

    def metric(tree, scene, sim_time_s, out, key="tick_us_median"):
        keys.append(key)
        return {"tree_a": 2.5, "tree_b": 3.0}[tree.name], sim_time_s

    monkeypatch.setattr(bench_tick, "episode_metric", metric)
    args = ["--against", "a", "--commit", "b", "--measure", "rtf", "--repeats", "2"]
    assert bench_tick.main(args) == 0
    out = capsys.readouterr().out
    assert set(keys) == {"real_time_factor"} and len(keys) == 6  # with the warm-up pair
    assert "metrics.real_time_factor [x] per pair" in out
    assert "median over 2: A 2.500 x, B 3.000 x, ratio B / A 1.200" in out


def test_measure_t_int_gives_the_median_prediction_of_two_commits(monkeypatch, capsys):
    """--measure t_int alternates lola bench's T_int (stand-ins for the two worktrees)."""
    bench_tick = _stand_in_worktrees(monkeypatch)
    figures = {"tree_a": (27.5, 6), "tree_b": (22.0, 6)}
    monkeypatch.setattr(bench_tick, "t_int_ms", lambda tree: figures[tree.name])
    monkeypatch.setattr(bench_tick, "episode_metric", lambda *a: pytest.fail("an episode ran"))
    args = ["--against", "a", "--commit", "b", "--measure", "t_int", "--repeats", "2"]
    assert bench_tick.main(args) == 0
    out = capsys.readouterr().out
    assert "   1  A   27.50  B   22.00  (step 6 / 6)" in out
    assert "median over 2: A 27.50 ms, B 22.00 ms, ratio B / A 0.800" in out


def test_the_t_int_subprocess_uses_only_what_the_bench_has():
    """The code the T_int measurement runs in each worktree compiles, and every name it
    imports exists (a real run takes a minute: the optimised paper_simulation episode)."""
    import ast

    import scripts.bench
    from scripts.bench_tick import _T_INT

    tree = ast.parse(_T_INT)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == "scripts.bench":
            for alias in node.names:
                assert hasattr(scripts.bench, alias.name), alias.name


def test_the_first_plans_of_a_checkout():
    from scripts.bench_tick import astar_expansion_us

    us, plans = astar_expansion_us(ROOT)
    assert 0.0 < us < 1e5 and len(plans) == 4 and all(p > 0.0 for p in plans)
