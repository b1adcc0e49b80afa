"""scripts/bench_budget_gain.py: the fraction of what a larger budget gains, its options."""

from __future__ import annotations

import pytest

import scripts.bench_budget_gain as gain


class FakeLoad:
    started = 0
    stopped = 0

    def __init__(self, out):
        FakeLoad.started += 1

    def stop(self):
        FakeLoad.stopped += 1


def fake_rows(name, log=print):
    rows = [(10.0, 9.0, 8.0), (10.0, 9.9, 9.8), (10.0, 9.5, 9.0)]  # V_ref, V_real, V_large
    out = []
    for i, (ref, real, large) in enumerate(rows):
        counted = ref - large >= gain.MIN_GAIN * ref
        fraction = (ref - real) / (ref - large) if counted else None
        out.append({"scene": name, "step": i, "fraction": fraction})
    return out


@pytest.fixture
def fakes(monkeypatch):
    FakeLoad.started = FakeLoad.stopped = 0
    monkeypatch.setattr(gain, "Load", FakeLoad)
    monkeypatch.setattr(gain, "scene_fractions", fake_rows)
    monkeypatch.setattr(gain.time, "sleep", lambda s: None)


def test_the_load_runs_unless_no_load_and_the_fractions_aggregate(fakes, capsys):
    assert gain.main(["--scenes", "flat", "slalom"]) == 0
    assert (FakeLoad.started, FakeLoad.stopped) == (1, 1)
    out = capsys.readouterr().out
    # per scene steps 0 and 2 count (each real budget reaches half the gain), step 1 not
    assert "min 0.5, median 0.5 over 4 of 6 steps" in out and "load: slalom" in out
    assert gain.main(["--scenes", "flat", "--no-load"]) == 0
    assert FakeLoad.started == 1
    assert "over 2 of 3 steps" in capsys.readouterr().out


def test_an_unknown_scene_is_one_line_and_exit_2(fakes, capsys):
    assert gain.main(["--scenes", "no_such_scene"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no_such_scene" in err[0]
    assert FakeLoad.started == 0


@pytest.mark.episode
def test_a_real_course_gives_a_row_per_step():
    rows = gain.scene_fractions("bar_step_over", log=lambda line: None)
    assert len(rows) >= 3
    for r in rows:
        assert r["v_large"] <= r["v_ref"] + 1e-9 and r["v_real"] <= r["v_ref"] + 1e-9
        assert r["fraction"] is None or 0.0 <= r["fraction"] <= 1.05
