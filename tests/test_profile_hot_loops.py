"""scripts/profile_hot_loops.py: cProfile's top entries of the prediction, A* and the tick."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "profile_hot_loops.py"


def profile(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], cwd=ROOT, capture_output=True, text=True
    )


def entries(section_text: str) -> list[str]:
    """The profile rows of one section (after its ncalls header)."""
    lines = section_text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.lstrip().startswith("ncalls"))
    return [line for line in lines[start + 1 :] if re.match(r"\s*\d", line)]


def test_the_sections_asked_with_their_top_entries():
    r = profile("--sections", "prediction", "astar", "--calls", "2", "--top", "3")
    assert r.returncode == 0, r.stdout + r.stderr
    sections = r.stdout.split("\n\n")
    assert sections[0].startswith("machine: ")
    prediction = next(s for s in sections if s.startswith("prediction:"))
    astar = next(s for s in sections if s.startswith("astar:"))
    assert "tick:" not in r.stdout
    assert re.search(r"step \d+, [\d.]+ ms per call \(2\)", prediction)
    assert re.search(r"\d+ expansions \(\d+ us each\)", astar)
    for text in (prediction, astar):
        assert len(entries(text)) == 3


def test_bad_input_is_one_line_and_exit_2():
    for args in (["--sections", "planner"], ["--top", "0"], ["--calls", "x"]):
        r = profile(*args)
        assert r.returncode == 2
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert "Traceback" not in r.stderr and r.stdout == ""


def test_the_tick_section_profiles_only_inside_the_tick():
    r = profile("--sections", "tick", "--top", "40")
    assert r.returncode == 0, r.stdout + r.stderr
    tick = r.stdout.split("\n\n")[1]
    assert re.match(r"tick: flat, 6 s, median [\d.]+ us over \d+ ticks", tick)
    rows = entries(tick)
    assert 0 < len(rows) <= 40
    assert any("control_law.py" in row for row in rows)
    assert not any("mj_step" in row or "stabilizer.py" in row for row in rows)
