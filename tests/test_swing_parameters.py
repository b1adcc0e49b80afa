"""The swing parameters travel as one SwingParameters from the footholds to summary.json, and
every footstep planner implements the whole FootstepPlanner protocol."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from optimizer.parameterization import KinematicBounds, ReducedParameterization
from planner.astar_footsteps import AStarFootsteps
from planner.exceptions import PlanningError
from planner.explicit_footsteps import ExplicitFootsteps
from planner.footstep_generator import FreeSpaceFootsteps
from planner.footstep_plan import Foothold, FootstepPlanner, foothold_at
from planner.planning_unit import PlanningUnit
from planner.swing_parameters import (
    NOMINAL_COM_HEIGHT_M,
    NOMINAL_DZ_M,
    SAGITTAL_FACTORS,
    VERTICAL_FACTORS,
    SwingParameters,
)
from planner.walking_pattern import MassModel, MovementParams, WalkingConfig
from scenes import Footstep, Obstacle, Pose2D

CONFIG = WalkingConfig(com_height_m=0.86)
MASSES = MassModel(40.0, 5.0, (0.0, 0.0, 0.1))


def unit(footsteps=None) -> PlanningUnit:
    return PlanningUnit(
        footsteps or FreeSpaceFootsteps(),
        CONFIG,
        MASSES,
        step_time_min_s=0.6,
        step_time_max_s=1.2,
        velocity_mps=0.3,
        control_period_s=0.0015,
    )


def test_summary_keys_and_raised() -> None:
    s = SwingParameters(0.12, -0.05, 0.87)
    assert s.as_dict() == {"dz": 0.12, "dy": -0.05, "H": 0.87, "pitch": 0.0, "toe_off": 0.0}
    # summaries written before the pitch and the toe-off read back level
    assert SwingParameters.from_dict({"dz": 0.12, "dy": -0.05, "H": 0.87}) == s
    assert SwingParameters.from_dict(s.as_dict()) == s
    assert s.raised and SwingParameters(NOMINAL_DZ_M, 0.02).raised
    assert not SwingParameters().raised
    assert s.with_com_height(0.9) == SwingParameters(0.12, -0.05, 0.9)
    with pytest.raises(PlanningError, match="dz_m must be >= 0"):
        SwingParameters(-0.01)


def test_foothold_swing_reaches_the_step_params_and_the_n3_parameterisation() -> None:
    stance = Foothold("right", 0.0, -0.095, 0.0, 0.0)
    raised = Foothold("left", 0.3, 0.095, 0.0, 0.0, SwingParameters(0.14, 0.06))
    step = unit().step_params(stance, raised)
    # dz, dy from the foothold, H from the walking config
    assert step.swing == SwingParameters(0.14, 0.06, 0.86)
    assert step.movement.vertical_m == tuple(f * 0.14 for f in VERTICAL_FACTORS)
    assert step.movement.sagittal_m == tuple(f * 0.06 for f in SAGITTAL_FACTORS)
    nominal = unit().step_params(stance, Foothold("left", 0.3, 0.095, 0.0, 0.0))
    assert nominal.swing == CONFIG.nominal_swing == SwingParameters(NOMINAL_DZ_M, 0.0, 0.86)
    # n3: p_opt is the step's swing; its summary form is SwingParameters.as_dict
    bounds = KinematicBounds(0.4, 0.42, 0.085, 0.1)
    n3 = ReducedParameterization(CONFIG, bounds)
    p = n3.initial(step)
    assert n3.as_dict(p) == step.swing.as_dict()
    assert n3.apply(p, step) == step
    assert n3.apply(np.array([0.05, 0.0, 0.9]), step).swing == SwingParameters(0.05, 0.0, 0.9)
    move = MovementParams.from_swing(SwingParameters(0.05, 0.0, 0.9))
    assert move.vertical_m == tuple(f * 0.05 for f in VERTICAL_FACTORS)
    assert move.swing == SwingParameters(0.05, 0.0, 0.9)


def test_nominal_values_are_the_walking_defaults() -> None:
    config = WalkingConfig()
    assert config.nominal_swing == SwingParameters()
    assert config.com_height_m == NOMINAL_COM_HEIGHT_M
    assert config.nominal_swing.dz_m == NOMINAL_DZ_M


def test_explicit_raised_clearance_is_a_step_over() -> None:
    steps = [
        Footstep("left", Pose2D(0.3, 0.095, 0.0), clearance_m=0.15),
        Footstep("right", Pose2D(0.6, -0.095, 0.0), clearance_m=NOMINAL_DZ_M),
        Footstep("left", Pose2D(0.6, 0.095, 0.0)),
    ]
    planner = ExplicitFootsteps(steps)
    stance = Foothold("right", 0.0, -0.095, 0.0, 0.0)
    swing = Foothold("left", 0.0, 0.095, 0.0, 0.0)
    plan = planner.plan(stance, swing, Pose2D(0.6, 0.0, 0.0), 10)
    assert [f.step_over for f in plan.footholds] == [True, False, False]
    assert [f.swing for f in plan.footholds] == [
        SwingParameters(0.15),
        SwingParameters(NOMINAL_DZ_M),
        None,
    ]
    # the planning unit carries them into the horizon's step parameters
    state_feet = {"right": stance, "left": swing}
    first = unit(planner).step_params(state_feet["right"], plan.footholds[0])
    assert first.swing == SwingParameters(0.15, 0.0, 0.86)
    # step_taken consumes the executed step
    planner.step_taken()
    assert planner.consumed == 1


def _protocol_members() -> list[str]:
    names = [n for n in vars(FootstepPlanner) if not n.startswith("_")]
    return names + list(inspect.get_annotations(FootstepPlanner))


def test_every_planner_implements_the_protocol() -> None:
    members = set(_protocol_members())
    assert {"plan", "update_obstacles", "exclude", "clear_exclusions", "forget_plan"} <= members
    assert {"last_stats", "replan_search_s", "step_taken", "supports_exclusions"} <= members
    bar = Obstacle(name="bar", shape="box", pos=(1.0, 0.0, 0.05), size=(0.05, 1.0, 0.1))
    planners = [
        FreeSpaceFootsteps(),
        ExplicitFootsteps([Footstep("left", Pose2D(0.3, 0.095, 0.0))]),
        AStarFootsteps([bar]),
    ]
    for planner in planners:
        for name in members:
            assert hasattr(planner, name), f"{type(planner).__name__} lacks {name}"
    free, explicit, astar = planners
    for fixed in (free, explicit):
        assert fixed.last_stats is None and fixed.replan_search_s == 0.0
        assert not fixed.supports_exclusions
        fixed.update_obstacles([bar])  # no-ops: nothing to raise
        fixed.exclude(foothold_at(Pose2D(0.3, 0.0, 0.0), "left", 0.19))
        fixed.clear_exclusions()
        fixed.forget_plan()
    assert astar.supports_exclusions and astar.last_stats is None
    assert astar.replan_search_s == astar.config.max_time_s
    stance = foothold_at(Pose2D(0.0, 0.0, 0.0), "right", 0.19)
    swing = foothold_at(Pose2D(0.0, 0.0, 0.0), "left", 0.19)
    plan = astar.plan(stance, swing, Pose2D(2.0, 0.0, 0.0), 10)
    assert astar.last_stats is not None and astar.last_stats.reason == plan.reason
    over = [f for f in plan.footholds if f.step_over]
    assert over and all(f.swing is not None and f.swing.raised for f in over)
