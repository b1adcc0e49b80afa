"""scripts/suite_overhead.py on synthetic suite folders."""

from __future__ import annotations

import json

import pytest

from scripts import suite_overhead


def fake_suite(folder, engine, workers, wall, episode_walls):
    (folder / "episodes").mkdir(parents=True)
    options = {"engine": engine, "workers": workers, "wall_time_s": wall}
    (folder / "suite.json").write_text(json.dumps({"options": options}))
    for i, w in enumerate(episode_walls):
        record = {"summary": {"wall_time_s": w}}
        (folder / "episodes" / f"e{i}.json").write_text(json.dumps({"record": record}))
    (folder / "episodes" / "bad.json").write_text(json.dumps({"record": {"error": "x"}}))


def test_overhead_per_episode(tmp_path, capsys):
    fake_suite(tmp_path / "local", "local", 2, 10.0, [4.0, 4.0, 5.0, 5.0])
    fake_suite(tmp_path / "ray", "ray", 2, 12.0, [4.0, 4.0, 5.0, 5.0])
    local = suite_overhead.suite_cost(tmp_path / "local")
    assert local["episodes"] == 4 and local["episode_wall_sum_s"] == 18.0
    assert local["overhead_per_episode_s"] == pytest.approx((10.0 * 2 - 18.0) / 4)
    assert suite_overhead.main([str(tmp_path / "local"), str(tmp_path / "ray")]) == 0
    out = capsys.readouterr().out
    assert "| ray | 2 | 4 | 12.0 | 18.0 | 1.50 |" in out


def test_a_folder_without_a_suite_is_exit_2(tmp_path, capsys):
    assert suite_overhead.main([str(tmp_path)]) == 2
    assert "not a finished lola suite folder" in capsys.readouterr().err
