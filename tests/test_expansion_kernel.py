"""The compiled expansion (planner.expansion_kernel) gives, to the bit, what the numpy
formulation it replaced gives (tests/expansion_reference.py): every child, cost, swing,
goal flag and heuristic of states that searches reach, and the pushed values and keys."""

from __future__ import annotations

import expansion_reference as reference
import numpy as np
import pytest

from planner.expansion_kernel import _keys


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
            assert len(got) == 14 and len(want) == 8
            for a, b in zip(got[:8], want, strict=True):
                assert a.dtype == b.dtype and np.array_equal(a, b), (name, n)
            if len(got[0]):  # the children's bounds
                assert got[8].tolist() == [got[0].min(), got[0].max(), got[1].min(), got[1].max()]
            keys = reference.push_keys(got[0], got[1], got[2], search.cfg)
            for a, b in zip(got[9:13], keys, strict=True):  # the closed-set keys, the yaws
                assert a.dtype == b.dtype and np.array_equal(a, b)
            closing += int(got[6].any())
            raised += int((got[4] != got[4].min(initial=0.0)).any())
    assert len(pairs) > 20
    if name == "flat":
        assert closing > 0  # the goal's closing steps were compared
    if name == "step_over_two_bars":
        assert raised > 0  # raised swings were compared


def test_keys_equal_the_numpy_formulation() -> None:
    """The closed-set keys round half to even as numpy did, also at exact halves."""
    search, pairs = reference.reached_states("slalom", 1)
    w, rasters = search._weights[1], search._rasters()
    r, a = search.cfg.key_resolution_m, search.cfg.key_resolution_rad
    rng = np.random.default_rng(11)
    for n in (0, 1, 7, 95):
        cx, cy = rng.uniform(-20.0, 20.0, n), rng.uniform(-20.0, 20.0, n)
        cyaw = rng.uniform(-7.0, 7.0, n)
        cx[: n // 3] = (rng.integers(-400, 400, n // 3) + 0.5) * r  # halves: round to even
        cyaw[: n // 4] = (rng.integers(-12, 12, n // 4) + 0.5) * a
        got = _keys(cx, cy, cyaw, r, a, w, rasters)
        want = reference.push_keys(cx, cy, cyaw, search.cfg)
        for u, v in zip(got[:4], want, strict=True):
            assert np.array_equal(u, v) and u.tolist() == v.tolist()


@pytest.mark.parametrize("name", ["paper_experiment", "slalom", "flat"])
def test_pushed_heuristics_equal_heuristic_at(name: str) -> None:
    """Each node's heuristic, computed with its expansion (`_keys`), is heuristic_at's."""
    search, _ = reference.reached_states(name, 1)
    nodes, _, _ = search.run()
    hmap = search.map if search.cfg.grid_heuristic else None
    assert len(nodes) > 100
    for n in nodes:
        assert n.h == search.p.heuristic_at(n.x, n.y, n.yaw, n.foot, search.goal, hmap)


def test_search_area_by_bounds_equals_the_children_mask() -> None:
    """children_arrays' shortcut (every child inside the search area by the children's
    bounds) and its mask give what the mask alone gives, for areas that cut the children."""
    search, pairs = reference.reached_states("slalom", 30)
    region = search.region
    for n, lift in pairs:
        full = search._expand(n.x, n.y, n.yaw, n.foot, lift)
        cx, cy = full[0], full[1]
        for cut in (None, "x0", "y1"):
            r = list(region)
            if cut == "x0" and len(cx):
                r[0] = float(np.median(cx))
            if cut == "y1" and len(cy):
                r[3] = float(np.median(cy))
            search.region = tuple(r)
            search.cache.clear()
            got = search.children_arrays(n.x, n.y, n.yaw, n.foot, lift)
            keep = (cx >= r[0]) & (cx <= r[2]) & (cy >= r[1]) & (cy <= r[3])
            assert len(got) == 8
            for a, b in zip(got, full[:8], strict=True):  # (the lists: the plans' test)
                assert np.array_equal(a, b[keep])
        search.region = region
