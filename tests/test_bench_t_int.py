"""`lola bench`'s largest T_int over an episode's steps picks the slowest step's prediction
(stand-in problems whose predictions take known times)."""

from __future__ import annotations

import time
from types import SimpleNamespace

from scripts import bench


def test_the_largest_t_int_is_the_slowest_steps(monkeypatch):
    durations = {0: 0.001, 1: 0.006, 2: 0.002}

    def problem(scene, detail, parameterization, gradient):
        assert (parameterization, gradient) == ("n3", "fd")

        def predict(p):
            t0 = time.perf_counter()
            while time.perf_counter() - t0 < durations[detail.index]:
                pass

        return SimpleNamespace(p0=None, predict=predict), None

    monkeypatch.setattr(bench, "step_problem", problem)
    details = [SimpleNamespace(index=i) for i in durations]
    worst_s, step = bench.largest_t_int(None, details, repeats=3)
    assert step == 1
    assert 0.006 <= worst_s < 0.05
