"""The analytic gradient (eq. 15) as the loop builds it agrees with central differences on the
steps of paper_simulation's deterministic episode: its stepping-over step and every step with
an active collision pair (swing leg and self pairs). The upper body's obstacle pairs are
active only in slalom's episode (the arms pass the posts): `python -m
scripts.gradient_agreement` checks those among the 20 steps of the shipped scenes it prints,
and test_sensitivity.py checks the term beside a post."""

import numpy as np
import pytest

from scripts.bench import stepping_over_step
from scripts.gradient_agreement import AGREEMENT_RTOL, agreement, episode_steps

pytestmark = pytest.mark.episode  # runs paper_simulation's episode (about 50 s)

H = 1e-5  # central-difference step (parameter units, m)


@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper_simulation")
    return episode_steps("paper_simulation", log=lambda *_: None, out_dir=out)


def test_stepping_over_step_agrees(episode):
    scene, steps = episode
    over = stepping_over_step(steps)
    r = agreement(scene, over, "n7", H)
    assert r.groups["env"] > 0  # the swing foot's pairs with the bar are active
    assert r.ratio < AGREEMENT_RTOL, (r.ratio, r.grad, r.grad_cd)


def test_steps_with_active_pairs_agree(episode):
    scene, steps = episode
    rows = [agreement(scene, d, "n3", H) for d in steps]
    active = [r for r in rows if sum(r.groups.values())]
    assert len(active) >= 2  # (3 before the step-over floors kept the swings off the bar)
    assert {k for r in active for k, v in r.groups.items() if v} >= {"env", "self"}
    ratios = np.array([r.ratio for r in active])
    assert ratios.max() < AGREEMENT_RTOL, [(r.step, r.ratio, r.switches) for r in active]
