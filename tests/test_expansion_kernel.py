"""The compiled expansion (planner.expansion_kernel) gives, to the bit, what the numpy
formulation it replaced gives (tests/expansion_reference.py): every child, cost, swing,
goal flag and heuristic of states that searches reach, and the pushed values and keys."""

from __future__ import annotations

import math

import expansion_reference as reference
import numpy as np
import pytest

from planner.expansion_kernel import push_values


@pytest.mark.parametrize(
    "name", ["step_over_two_bars", "clutter", "paper_experiment", "flat", "slalom"]
)
def test_expansion_equals_the_numpy_formulation(name: str) -> None:
    search, pairs = reference.reached_states(name, 120)
    closing = raised = 0
    for escaping in (False, True):
        search.escaping = escaping
        for n, lift in pairs[: None if not escaping else 20]:
            got = search._expand(n.x, n.y, n.yaw, n.foot, lift)
            want = reference.expand(search, n.x, n.y, n.yaw, n.foot, lift)
            assert len(got) == len(want) == 8
            for a, b in zip(got, want, strict=True):
                assert a.dtype == b.dtype and np.array_equal(a, b), (name, n)
            closing += int(got[6].any())
            raised += int((got[4] != got[4].min(initial=0.0)).any())
    assert len(pairs) > 20
    if name == "flat":
        assert closing > 0  # the goal's closing steps were compared
    if name == "step_over_two_bars":
        assert raised > 0  # raised swings were compared


def test_push_values_equal_the_numpy_formulation() -> None:
    rng = np.random.default_rng(11)
    r, a = 0.05, math.radians(15.0)
    for n in (0, 1, 7, 95):
        cost, h = rng.uniform(0.0, 3.0, n), rng.uniform(0.0, 20.0, n)
        closes = rng.random(n) < 0.2
        cx, cy = rng.uniform(-20.0, 20.0, n), rng.uniform(-20.0, 20.0, n)
        cyaw = rng.uniform(-7.0, 7.0, n)
        cx[: n // 3] = (rng.integers(-400, 400, n // 3) + 0.5) * r  # halves: round to even
        cyaw[: n // 4] = (rng.integers(-12, 12, n // 4) + 0.5) * a
        args = (1.25, cost, h, closes, cx, cy, cyaw, 3.0, r, a)
        got, want = push_values(*args), reference.push_values(*args)
        for u, v in zip(got, want, strict=True):
            assert np.array_equal(u, v) and u.tolist() == v.tolist()
