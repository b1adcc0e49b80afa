"""The perception benchmark runs and prints each stage's time."""

from __future__ import annotations

from scripts.bench_perception import STAGES, main


def test_bench_prints_every_stage(capsys):
    assert main(["--frames", "1"]) == 0
    out = capsys.readouterr().out
    for stage in (*STAGES, "total"):
        assert f"\n{stage} " in out
    assert "clusters 6" in out and "map 6" in out  # the six bodies of the scene were found
