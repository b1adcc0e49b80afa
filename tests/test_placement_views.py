"""robot/placement_views.py: one live array over pinocchio's vectors of placements."""

import numpy as np
import pinocchio as pin
import pytest

from robot.kinematics import load_pin_model
from robot.placement_views import PlacementLayoutError, placement_view


@pytest.mark.parametrize("vector", ["oMi", "oMf"])
def test_the_view_follows_every_placement_as_pinocchio_writes_it(vector):
    """After each forward kinematics at a random configuration, row i of the view is
    [R[:, 0], R[:, 1], R[:, 2], t] of element i, bit for bit, without rebuilding the view."""
    model = load_pin_model()
    data = model.createData()
    view = placement_view(getattr(data, vector))
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = pin.neutral(model)
        q[7:] += rng.uniform(-0.4, 0.4, model.nq - 7)
        q[:3] = rng.normal(size=3)
        pin.framesForwardKinematics(model, data, q)
        placements = getattr(data, vector)
        assert view.shape == (len(placements), 12)
        for i, M in enumerate(placements):
            assert np.array_equal(view[i, :9], M.rotation.T.reshape(-1)), i  # column-major
            assert np.array_equal(view[i, 9:], M.translation), i
    assert not view.flags.writeable


def test_placements_not_in_one_block_are_refused():
    one_block = pin.StdVec_SE3()
    for _ in range(3):
        one_block.append(pin.SE3.Random())
    placement_view(one_block)  # appended into one vector: one block
    separate = [pin.SE3.Random() for _ in range(3)]
    with pytest.raises(PlacementLayoutError, match="per-element views"):
        placement_view(separate)
