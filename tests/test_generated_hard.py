"""A search that runs out is not an unreachable goal (issue 14 item 8): every hard course
of `lola generate` for two seeds ends as the generator expects (its goal reached, or the
unreachable stop where its own route check found no route), heuristic mode, deterministic
budgets, two episodes at a time."""

from __future__ import annotations

import subprocess
import sys

import pytest

from scripts import suite

#: Seeds never shipped as scenes; 10 hard courses each.
SEEDS = (7, 31)
COUNT = 10


@pytest.mark.episode
def test_every_generated_hard_course_ends_as_its_generator_expects(tmp_path):
    generators = [
        subprocess.Popen(
            [sys.executable, "-m", "scripts.cli", "generate", "--seed", str(seed),
             "--difficulty", "hard", "--count", str(COUNT), "--out", str(tmp_path / str(seed))],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        for seed in SEEDS
    ]
    for g in generators:
        _, err = g.communicate(timeout=900)
        assert g.returncode == 0, err
    scenes = sorted(str(p) for seed in SEEDS for p in (tmp_path / str(seed)).glob("*.toml"))
    assert len(scenes) == COUNT * len(SEEDS)
    result = suite.run_suite(
        scenes, tmp_path / "suite", modes=("heuristic",), workers=2, deterministic=True,
        progress=False,
    )  # fmt: skip
    missed = [
        f"{e['scene']}: {e.get('stop_reason')} (expect {e.get('expect')})"
        for e in result["episodes"]
        if not e.get("ok")
    ]
    assert len(result["episodes"]) == len(scenes)
    assert not missed, missed
