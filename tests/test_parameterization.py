"""Parameter sets: n3 and n7 round-trip, bounds from the kinematics, a third one plugs in."""

import dataclasses
import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from optimizer.budget import CountBudget
from optimizer.optimize_step import optimize
from optimizer.parameterization import (
    PARAMETERIZATIONS,
    FootPitchExtension,
    KinematicBounds,
    make_parameterization,
)
from optimizer.prediction import Prediction
from planner.footstep_plan import Foothold
from planner.swing_parameters import VERTICAL_FACTORS, SwingParameters
from planner.walking_pattern import MovementParams, StepParams, WalkingConfig

CONFIG = WalkingConfig()


def fake_prediction(cost):
    z = np.zeros(1)
    return Prediction(
        np.zeros(2),
        np.zeros((2, 1)),
        float(cost),
        True,
        "feasible",
        z,
        z,
        np.zeros((1, 3)),
        np.zeros((1, 2, 3)),
        0.01,
    )


@pytest.fixture(scope="module")
def limits():
    return KinematicBounds.from_robot()


def step():
    return StepParams(
        Foothold("left", 0.3, 0.1, 0.0, 0.0),
        0.8,
        MovementParams.from_swing(SwingParameters(0.03, 0.0, 0.88)),
    )


def test_round_trip_and_bounds(limits):
    for name, n in (("n3", 3), ("n7", 7)):
        param = make_parameterization(name, CONFIG, limits)
        p = param.initial(step())
        assert p.shape == (n,)
        np.testing.assert_allclose(param.initial(param.apply(p, step())), p)
        lo, hi = param.bounds(step(), 0.3)
        assert np.all(lo <= p) and np.all(p <= hi)
    n3 = make_parameterization("n3", CONFIG, limits)
    moved = n3.apply(np.array([0.1, 0.02, 0.9]), step()).movement
    assert moved.vertical_m == pytest.approx(tuple(0.1 * f for f in VERTICAL_FACTORS))
    assert n3.as_dict(np.array([0.1, 0.02, 0.9])) == {
        "dz": 0.1, "dy": 0.02, "H": 0.9, "pitch": 0.0, "toe_off": 0.0
    }  # fmt: skip
    # the planner's pitch and toe-off ride along unchanged in both parameterisations
    pitched = dataclasses.replace(
        step(), movement=dataclasses.replace(step().movement, pitch_rad=0.3, toe_off_rad=0.2)
    )
    for name in ("n3", "n7"):
        param = make_parameterization(name, CONFIG, limits)
        out = param.apply(param.initial(pitched), pitched)
        assert (out.movement.pitch_rad, out.movement.toe_off_rad) == (0.3, 0.2)
        d = param.as_dict(param.initial(pitched), pitched)
        assert (d["pitch"], d["toe_off"]) == (0.3, 0.2)
    with pytest.raises(ValueError, match="available"):
        make_parameterization("n5", CONFIG, limits)


def test_bounds_follow_the_leg_geometry(limits):
    assert limits.thigh_m == pytest.approx(0.42) and limits.shank_m == pytest.approx(0.42)
    h_lo, h_hi = limits.com_height_range(0.3)
    # the nominal height lies inside, and longer steps allow less height (knees reach)
    assert h_lo < CONFIG.com_height_m < h_hi
    assert limits.com_height_range(0.5)[1] < h_hi
    assert 0.1 < limits.max_dz_m(0.88) < 0.5


def test_com_height_keeps_the_rear_ankle_in_range(limits):
    # at H_min the flat rear foot half a step behind the hip has its ankle at the margined
    # bound (the ankle, not the knee's 100 degrees, sets H_min from 0.1 m steps on); 1 cm
    # lower it would be past it; long steps get a single H, the ankle's
    from planner.step_over import leg_ik

    top = limits.com_above_hip_m + limits.ankle_height_m
    for length in (0.1, 0.3, 0.45, 0.55, 0.65):
        h_lo, h_hi = limits.com_height_range(length)
        assert h_lo <= h_hi
        ankle = leg_ik(-0.5 * length, h_lo - top, limits.thigh_m, limits.shank_m)[2]
        assert ankle == pytest.approx(limits.ankle_flexion_max_rad, abs=1e-4)
        lower = leg_ik(-0.5 * length, h_lo - 0.01 - top, limits.thigh_m, limits.shank_m)[2]
        assert lower > limits.ankle_flexion_max_rad + 0.01
    assert limits.com_height_range(0.65)[0] == limits.com_height_range(0.65)[1]
    assert limits.ankle_flexion_max_rad == pytest.approx(math.radians(48.0 - 5.0))


def test_a_step_over_keeps_at_least_the_planners_clearance(limits):
    # the optimiser may raise a step-over's swing, never lower it below the planner's design
    # (n3 and n7, with and without the pitch extension); ordinary steps keep the nominal floor
    over = StepParams(
        Foothold("left", 0.6, 0.1, 0.0, 0.0, swing=SwingParameters(0.19, 0.05, 0.88)),
        1.8,
        MovementParams.from_swing(SwingParameters(0.21, 0.05, 0.88, 0.4, 0.2)),
    )
    for name in ("n3", "n7"):
        param = make_parameterization(name, CONFIG, limits)
        lo_plain, _ = param.bounds(step(), 0.3)
        lo, hi = param.bounds(over, 0.6)
        if name == "n3":
            assert lo[0] == pytest.approx(0.19) and lo_plain[0] == pytest.approx(0.03)
        else:
            np.testing.assert_allclose(lo[0:3], 0.19 * np.asarray(VERTICAL_FACTORS))
            np.testing.assert_allclose(lo_plain[0:3], 0.03 * np.asarray(VERTICAL_FACTORS))
        assert np.all(lo <= hi)
        lo_x, _ = FootPitchExtension(param).bounds(over, 0.6)
        np.testing.assert_array_equal(lo_x[: param.n], lo)


def test_a_third_parameterization_needs_no_change_to_the_optimiser(limits):
    @dataclass(frozen=True)
    class HeightOnly:
        config: WalkingConfig
        limits: KinematicBounds
        name: str = "h"
        n: int = 1
        labels: tuple[str, ...] = ("H",)

        def initial(self, s):
            return np.array([s.movement.com_height_m])

        def apply(self, p, s):
            return replace(s, movement=replace(s.movement, com_height_m=float(p[0])))

        def bounds(self, s, step_length_m=0.3):
            lo, hi = self.limits.com_height_range(step_length_m)
            return np.array([lo]), np.array([hi])

        def as_dict(self, p):
            return {"H": float(p[0])}

    PARAMETERIZATIONS["h"] = HeightOnly
    try:
        param = make_parameterization("h", CONFIG, limits)

        lo, hi = param.bounds(step(), 0.3)
        target = float(lo[0] + 0.25 * (hi[0] - lo[0]))  # inside the box, 2 cm from 0.88

        def predict(p):
            h = param.apply(p, step()).movement.com_height_m
            return fake_prediction(1e3 * (h - target) ** 2 + 1)

        res = optimize(predict, param.initial(step()), lo, hi, param.labels, CountBudget(30))
        assert res.cost_opt < res.cost_ref and abs(res.p_opt[0] - target) < 0.01
    finally:
        del PARAMETERIZATIONS["h"]
