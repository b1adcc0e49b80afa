"""The feet against a walkable box: its top lowered by the skin (d_a), so a sole resting
on it is not pushed off; the other leg geoms, and every geom against a box that is not
walkable, meet the whole box."""

import numpy as np
import pinocchio as pin
import pytest

from robot.collision_geometry import FEET_PROXY_SUFFIX, feet_proxy
from robot.collision_model import ALL, CollisionConfig, CollisionModel
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import home_qpos
from scenes import Obstacle, parse_scene, scenes_dir

TOP_M = 0.10
LIFT_M = 0.02  # the soles hover this far above the top [m]


BAR = {"name": "bar", "shape": "box", "size": [0.1, 0.8, 0.1], "pos": [0.35, 0.0, 0.17]}


def _model(walkable: bool, skin_m: float = 0.05, others=(), top=True):
    box = {"name": "top", "shape": "box", "size": [0.6, 0.6, TOP_M], "pos": [0.0, 0.0, 0.05]}
    scene = parse_scene(
        {
            "start": {"pose": [-4.0, 0.0, 0.0]},
            "goal": {"pose": [4.0, 0.0, 0.0], "velocity": 0.3},
            "obstacles": ([{**box, "walkable": walkable}] if top else []) + list(others),
        },
        source="test_feet_proxy",
        folder=scenes_dir(),
    )
    return CollisionModel(load_pin_model(), scene, CollisionConfig(walkable_skin_m=skin_m))


def _distances(cm, lift_m=LIFT_M):
    """Every pair's distance [m] with the robot standing, soles `lift_m` above the top."""
    model = cm.model
    data = model.createData()
    q = mj_to_pin_q(home_qpos())
    q[2] += TOP_M + lift_m
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    res = cm.compute(q, data, active_distance_m=10.0, pairs=ALL, cull=False)
    return {cm.pair_names[k]: d for k, d in zip(res.pair_index, res.distance_m, strict=True)}


@pytest.fixture(scope="module")
def sole_gap_m():
    """How far the soles' lowest point is above the floor in `home` (about 0)."""
    flat = _distances(_model(walkable=False))
    return flat[("right_foot", "top")] - LIFT_M


def test_a_sole_over_a_walkable_top_is_the_skin_farther_from_it(sole_gap_m):
    plain, walkable = _distances(_model(False)), _distances(_model(True))
    for side in ("left", "right"):
        for part in ("foot", "toe", "ankle"):
            pair = (f"{side}_{part}", "top")  # reported under the obstacle's name
            assert walkable[pair] == pytest.approx(plain[pair] + 0.05, abs=1e-7)
        for part in ("shank", "thigh"):  # the rest of the leg meets the whole box
            pair = (f"{side}_{part}", "top")
            assert walkable[pair] == plain[pair]
    assert plain[("right_foot", "top")] == pytest.approx(LIFT_M + sole_gap_m, abs=1e-7)


def test_a_sole_resting_on_a_walkable_top_is_outside_the_activation_distance(sole_gap_m):
    resting = _distances(_model(True), lift_m=-sole_gap_m)
    leg = {pair: d for pair, d in resting.items() if pair[1] == "top"}
    assert len(leg) >= 10 and min(leg.values()) >= 0.05 - 1e-7, leg
    plain = _distances(_model(False), lift_m=-sole_gap_m)
    assert min(d for pair, d in plain.items() if pair[1] == "top") < 0.02  # the plain box: near


def test_obstacles_after_a_walkable_box_keep_their_pairs():
    """The proxy's geometry is added after its box: the pairs of what follows are the same
    as without the walkable box."""
    both = _distances(_model(True, others=[BAR]))
    alone = _distances(_model(True, others=[BAR], top=False))
    bar = {pair: d for pair, d in alone.items() if pair[1] == "bar"}
    assert len(bar) >= 10 and all(both[pair] == d for pair, d in bar.items())


def test_the_skin_is_a_setting():
    near = _distances(_model(True, skin_m=0.03))
    far = _distances(_model(True, skin_m=0.08))
    assert far[("left_foot", "top")] - near[("left_foot", "top")] == pytest.approx(0.05, abs=1e-7)


def test_a_top_lower_than_the_skin_has_no_feet_pairs():
    cm = _model(True, skin_m=0.12)  # the box is 0.10 high
    names = {pair for pair in cm.pair_names if pair[1] == "top"}
    assert ("left_shank", "top") in names and ("left_foot", "top") not in names


def test_the_proxy_is_the_box_with_its_top_lowered():
    box = Obstacle("b", "box", (1.0, 2.0, 0.2), yaw=0.3, size=(0.5, 0.4, 0.4), walkable=True)
    proxy = feet_proxy(box, 0.05)
    assert proxy.name == "b" and not proxy.walkable and FEET_PROXY_SUFFIX.startswith("/")
    assert proxy.pos[2] + 0.5 * proxy.size[2] == pytest.approx(box.top_z_m - 0.05)
    assert proxy.pos[2] - 0.5 * proxy.size[2] == pytest.approx(0.0)  # same bottom
    assert (proxy.yaw, proxy.size[:2]) == (box.yaw, box.size[:2])
    assert feet_proxy(box, 0.4) is None
    assert np.isclose(feet_proxy(box, 0.0).size[2], 0.4)
