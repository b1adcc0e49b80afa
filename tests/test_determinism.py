"""Same scene, seed and options with `--deterministic`: the same summary.json, apart from
wall-clock fields, in this process and in a 2-worker suite.

Stripped before comparing: ``wall_time_s``, ``metrics.real_time_factor``,
``metrics.tick_us_median``, and per step ``plan_time_s`` and ``predict_time_s``.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

from scenes import load_scene
from scripts import suite
from sim.episode import EpisodeOptions, run_episode

WALL_CLOCK_TOP = ("wall_time_s",)
WALL_CLOCK_METRICS = ("real_time_factor", "tick_us_median")
WALL_CLOCK_STEP = ("plan_time_s", "predict_time_s")


def strip_wall_clock(summary: dict) -> dict:
    s = copy.deepcopy(summary)
    for key in WALL_CLOCK_TOP:
        s.pop(key)
    for key in WALL_CLOCK_METRICS:
        s["metrics"].pop(key)
    for step in s["steps"]:
        for key in WALL_CLOCK_STEP:
            step.pop(key, None)
    s.pop("scene")  # the two copies of the scene differ only in their names
    return s


def test_deterministic_summaries_match_in_process_and_in_workers(tmp_path, steps_in_place_toml):
    paths = [tmp_path / "tiny_a.toml", tmp_path / "tiny_b.toml"]
    for p in paths:
        p.write_text(steps_in_place_toml(3))
    direct = run_episode(
        load_scene(paths[0]),
        EpisodeOptions(
            out_dir=tmp_path / "direct",
            record=False,
            progress=False,
            optimizer=suite.optimizer_config("optimized", deterministic=True),
        ),
    ).summary
    assert direct["seed"] == 3 and len(direct["steps"]) == 2
    assert all("cost_opt" in s for s in direct["steps"])

    out = tmp_path / "suite"
    suite.run_suite(
        [str(p) for p in paths],
        out,
        modes=("optimized",),
        workers=2,
        deterministic=True,
        progress=False,
    )
    expected = strip_wall_clock(direct)
    for name in ("tiny_a", "tiny_b"):
        path = Path(out) / name / "optimized" / "seed3" / "summary.json"
        got = json.loads(path.read_text())
        assert got["scene"] == name
        assert strip_wall_clock(got) == expected, name
    assert json.loads((tmp_path / "direct" / "summary.json").read_text()) == direct
