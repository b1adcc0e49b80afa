"""The compiled candidate steps (planner.candidate_kernel) are, to the bit, the action set,
the nominal steps (Search._nominal) and the exact goal foothold as the numpy formulation
assembled them (tests/expansion_reference.py), on states that searches reach."""

from __future__ import annotations

import math

import expansion_reference as reference
import numpy as np
import pytest

from planner.footstep_plan import other_foot


@pytest.mark.parametrize("name", ["paper_experiment", "flat", "slalom", "walk_around_block"])
def test_candidates_equal_the_numpy_formulation(name: str) -> None:
    search, pairs = reference.reached_states(name, 150)
    nominal = snapped = 0
    for n, _ in pairs:
        new_foot = other_foot(n.foot)
        side = 1.0 if new_foot == "left" else -1.0
        c, s = math.cos(n.yaw), math.sin(n.yaw)
        args = (n.x, n.y, n.yaw, n.foot, new_foot, side, c, s)
        cand = search._candidates(*args)
        fwd, lat, turn, only_over = reference.actions(search, *args)
        assert cand.shape == (9, len(fwd))
        for row, want in zip((0, 1, 2), (fwd, lat, turn), strict=True):
            assert np.array_equal(cand[row], want)
        assert np.array_equal(cand[8] > 0.0, only_over)
        cyaw = n.yaw + turn
        assert np.array_equal(cand[5], cyaw)
        assert np.array_equal(cand[6], np.cos(cyaw)) and np.array_equal(cand[7], np.sin(cyaw))
        extra = len(fwd) - len(search._templates[next(iter(search._templates))][0])
        nominal += int(extra > 0)
        snapped += int(search._snap(*args).size > 0)
    assert nominal > len(pairs) // 2  # the nominal steps were compared
    if name == "flat":
        assert snapped > 0  # and the exact goal foothold
