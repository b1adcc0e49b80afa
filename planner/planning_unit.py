"""The planning unit called before every step: footsteps, step time, walking pattern.

Footholds come from a `FootstepPlanner` (the free-space generator, explicit scene footsteps,
the A* planner among obstacles), the step time from eq. (9), the initial movement
parameters p_mv from the footholds' swing parameters (dz and dy as the footstep planner set
them, else the nominal ones; H the config's), and the pattern from `traj` (eq. 1) over the
horizon. `StepPlan.params[i].swing` is step i's `SwingParameters`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from planner.exceptions import PlanningError
from planner.footstep_plan import Foothold, FootstepPlan, FootstepPlanner, other_foot
from planner.step_over import VERTICAL_PEAK
from planner.step_time import step_length_along, step_time_s
from planner.trailing_foot import design_foot_pitch
from planner.walking_pattern import (
    MassModel,
    MovementParams,
    PatternState,
    StepParams,
    StepPattern,
    WalkingConfig,
    stop_pattern,
    traj,
)
from scenes import Pose2D

#: The raised swing foot's mean speed along its path [m/s]: it bounds a step-over's time.
#: (A normal 0.3 m step's swing moves at about 0.6 m/s; HRP-2's step-over planner gives a
#: step-over single support 1.5 s.)
MAX_RAISED_SWING_SPEED_MPS = 0.8


def raised_swing_time_s(lift_off: Foothold, foothold: Foothold, config: WalkingConfig) -> float:
    """The shortest step time [s] of a raised swing from `lift_off` to `foothold`: its single
    support carries the foot along about its horizontal length plus twice its peak
    (up and down) at :data:`MAX_RAISED_SWING_SPEED_MPS`."""
    swing = foothold.swing
    length = math.hypot(foothold.x - lift_off.x, foothold.y - lift_off.y)
    peak = swing.dz_m * VERTICAL_PEAK
    single = (length + 2.0 * peak) / MAX_RAISED_SWING_SPEED_MPS
    return single / (1.0 - config.double_support_fraction)


@dataclass
class StepPlan:
    """What the planning unit decided for the next step."""

    pattern: StepPattern
    footsteps: FootstepPlan
    params: tuple[StepParams, ...]  # p_wp of the horizon, params[0] is the next step
    plan_time_s: float  # wall time of the planning [s]
    is_stop: bool  # no step: the robot comes to rest between its feet


class PlanningUnit:
    """Plans the next step from the planned state at the end of the previous one."""

    def __init__(
        self,
        footsteps: FootstepPlanner,
        config: WalkingConfig,
        masses: MassModel,
        *,
        step_time_min_s: float,
        step_time_max_s: float,
        velocity_mps: float,
        control_period_s: float,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.footsteps = footsteps
        self.clock = clock  # times `StepPlan.plan_time_s` [s]
        self.config = config
        self.masses = masses
        self.t_min = step_time_min_s
        self.t_max = step_time_max_s
        self.velocity_mps = velocity_mps
        self.dt = control_period_s

    def set_velocity(self, velocity_mps: float) -> None:
        """Change the desired mean speed v_des [m/s] that eq. (9) uses from the next plan on
        (a scene's ``[[commands]]`` velocity).

        Raises:
            PlanningError: ``velocity_mps`` is not a finite number > 0.
        """
        v = float(velocity_mps)
        if not (math.isfinite(v) and v > 0.0):
            raise PlanningError(
                f"velocity_mps must be a finite speed > 0 m/s, got {velocity_mps!r}"
            )
        self.velocity_mps = v

    def step_params(
        self, stance: Foothold, foothold: Foothold, lift_off: Foothold | None = None
    ) -> StepParams:
        """p_wp of one step: eq. (9) step time (on the control grid) and the initial p_mv.

        dz and dy are the foothold's swing (raised by the planner where the leg steps over
        an obstacle), else the config's nominal swing; H is the config's (the toe-off and
        the swing pitch are designed on the pattern, :meth:`plan`). A raised swing from
        `lift_off` takes at least :func:`raised_swing_time_s` (possibly longer than the
        scene's largest step time: the leg needs the time to carry the foot over).
        """
        dl = step_length_along((stance.x, stance.y), (foothold.x, foothold.y), stance.yaw)
        t = step_time_s(dl, self.velocity_mps, self.t_min, self.t_max)
        if lift_off is not None and foothold.swing is not None and foothold.swing.raised:
            t = max(t, raised_swing_time_s(lift_off, foothold, self.config))
        t = max(self.dt, round(t / self.dt) * self.dt)
        if foothold.swing is None:
            swing = self.config.nominal_swing
        else:
            swing = foothold.swing.with_com_height(self.config.com_height_m)
        return StepParams(foothold, t, MovementParams.from_swing(swing))

    def stop(self, state: PatternState, reason: str) -> StepPlan:
        """A plan without a step: the robot comes to rest between its feet (`reason`: why,
        the footstep plan's reason, e.g. "no_progress")."""
        t0 = self.clock()
        pattern = stop_pattern(state, self.config, self.masses)
        elapsed = self.clock() - t0
        return StepPlan(pattern, FootstepPlan((), False, reason), (), elapsed, True)

    def plan(
        self,
        state: PatternState,
        swing_foot: str,
        goal: Pose2D,
        search_time_s: float | None = None,
    ) -> StepPlan:
        """The next step from `state` towards `goal`, swinging `swing_foot` (module
        docstring); `search_time_s`: the most wall time the footstep search may take [s]
        (the A* planner's ``time_limit_s``; only given to a planner that searches), None: its
        own limits."""
        t0 = self.clock()
        stance_foot = other_foot(swing_foot)
        limit = {} if search_time_s is None else {"time_limit_s": search_time_s}
        plan = self.footsteps.plan(
            state.feet[stance_foot], state.feet[swing_foot], goal, self.config.horizon_steps,
            **limit,
        )  # fmt: skip
        if not plan.footholds or plan.reason == "unreachable":
            # nothing to walk (at the goal), or the goal cannot be reached: stop safely here
            pattern = stop_pattern(state, self.config, self.masses)
            return StepPlan(pattern, plan, (), self.clock() - t0, True)
        params = []
        feet = dict(state.feet)
        for f in plan.footholds[: self.config.horizon_steps]:
            params.append(self.step_params(feet[other_foot(f.foot)], f, feet[f.foot]))
            feet[f.foot] = f
        pattern = traj(state, params, self.config, self.masses, stop_at_end=True)
        # the next step's toe-off and swing pitch, from where its pattern puts hip and foot
        swing = design_foot_pitch(pattern, params[0])
        if swing != params[0].swing:
            params[0] = replace(params[0], movement=MovementParams.from_swing(swing))
            pattern = traj(state, params, self.config, self.masses, stop_at_end=True)
        return StepPlan(pattern, plan, tuple(params), self.clock() - t0, False)
