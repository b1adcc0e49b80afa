"""The 9 ms prediction against the 1.5 ms one on every step of the shipped courses.

Counted apart (`scripts/prediction_agreement.py`): on the steps that pass within 0.3 m of an
obstacle the verdicts agree on all but one and V agrees within 10 % on every step; on the
others both agree on at least 95 % of the steps.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import pytest

from scenes.scene_file import list_scenes
from scripts.prediction_agreement import agrees, scene_rows


@pytest.mark.episode
def test_the_9ms_prediction_agrees_with_the_1p5ms_one():
    names = [p.stem for p in list_scenes()]
    with ProcessPoolExecutor(max_workers=2) as pool:
        rows = [r for rows in pool.map(scene_rows, names) for r in rows]
    near = [r for r in rows if r["near"]]
    far = [r for r in rows if not r["near"]]
    assert len(near) >= 20 and len(far) >= 50, (len(near), len(far))
    near_flags = [agrees(r) for r in near]
    bad_verdicts = [r for r, f in zip(near, near_flags, strict=True) if not f[0]]
    bad_costs = [r for r, f in zip(near, near_flags, strict=True) if not f[1]]
    assert len(bad_verdicts) <= 1, bad_verdicts
    assert not bad_costs, bad_costs
    far_ok = sum(all(agrees(r)) for r in far)
    assert far_ok >= 0.95 * len(far), [r for r in far if not all(agrees(r))]
