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


def test_measure_astar_gives_the_median_expansion_of_two_commits():
    r = bench("--against", "HEAD", "--commit", "HEAD", "--measure", "astar", "--repeats", "1")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "median A* expansion [us] per pair" in r.stdout
    pattern = r"^\s+1\s+A\s+([\d.]+)\s+B\s+([\d.]+)\s+"
    pattern += r"\(first plans A ([\d, ]+) ms, B ([\d, ]+) ms\)$"
    pair = re.search(pattern, r.stdout, re.M)
    assert pair, r.stdout
    assert all(0.0 < float(pair.group(k)) < 1e5 for k in (1, 2))
    assert all(len(pair.group(k).split(", ")) == 4 for k in (3, 4))  # four first plans
    assert re.search(r"median over 1: A [\d.]+ us, B [\d.]+ us, ratio B / A [\d.]+", r.stdout)
