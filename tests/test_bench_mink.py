"""`lola bench`'s comparison of the controller tick with mink's solve_ik
(scripts/bench_mink.py; mink comes with the `bench` extra, which the tests install)."""

from __future__ import annotations

import numpy as np
import pytest

import scripts.bench_mink as bench_mink
from robot.model import CONTROL_PERIOD_S


@pytest.fixture(scope="module")
def ticks():
    return bench_mink.controller_ticks("slalom", time_limit_s=2.0)


def test_mink_follows_the_controllers_references(ticks):
    refs, ours, active = ticks
    assert len(refs) == len(ours) == len(active) > 1000
    assert np.all(ours > 0)
    # the references move: the robot walks
    assert np.ptp([r.com_pos_m[0] for r in refs]) > 0.1
    times, worst_m = bench_mink.mink_ticks(refs, CONTROL_PERIOD_S)
    assert times.shape == (len(refs),) and np.all(times > 0)
    assert worst_m < 0.01  # the same tasks, solved: the soles within 1 cm of the references


def test_without_mink_the_comparison_says_so(monkeypatch):
    monkeypatch.setattr(bench_mink, "mink_installed", lambda: False)
    lines = []
    out = bench_mink.tick_comparison(lines.append, "flat", time_limit_s=0.3)
    assert out["mink_tick_us"] is None and out["tick_us"] > 0
    assert any("mink is not installed" in line for line in lines)
