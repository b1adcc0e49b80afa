"""The optimiser's entry point in the loop: evaluate and optimise the next step's p_opt.

Called by the episode after the planning unit: it predicts the planner's (heuristic) set,
repairs it when infeasible, improves it by gradient descent within the budget (unless the
mode is `heuristic`, `lola run --no-optimize`, where only the prediction runs), and returns
the pattern of the chosen set.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from optimizer.budget import CostRecord, CountBudget, WallClockBudget
from optimizer.exceptions import OptimizerError
from optimizer.gradient import (
    ANALYTIC_GRADIENT_COST,
    GRADIENTS,
    AnalyticGradient,
    GradientProvider,
    MixedGradient,
)
from optimizer.optimize_step import OptimizerConfig, StepOptimization, optimize
from optimizer.parameterization import (
    FootPitchExtension,
    KinematicBounds,
    Parameterization,
    make_parameterization,
)
from optimizer.prediction import PredictionConfig, Predictor
from optimizer.sensitivity import ForwardSensitivity
from planner.footstep_plan import other_foot
from planner.planning_unit import StepPlan
from planner.walking_pattern import (
    MassModel,
    PatternState,
    StepParams,
    StepPattern,
    WalkingConfig,
    traj,
)
from robot.control_law import ControlLaw


@dataclass(frozen=True)
class StepOptimizerConfig:
    """Options of the optimisation in the loop (the `lola run` flags).

    Attributes:
        optimize: Re-initialisation and descent on (False: `--no-optimize`).
        parameterization: "n3" or "n7" (`--params`).
        budget_s: Wall-time budget per step [s]; None: the step's own time (`--budget`).
        deterministic: Count integrations instead of time (`--deterministic`).
        max_integrations: The count budget in deterministic mode.
        gradient: "fd" (forward differences) or "analytic" (eq. 15, `--gradient`).
    """

    optimize: bool = True
    parameterization: str = "n3"
    budget_s: float | None = None
    deterministic: bool = False
    max_integrations: int = 40
    gradient: str = "fd"
    prediction: PredictionConfig = field(default_factory=PredictionConfig)
    descent: OptimizerConfig = field(default_factory=OptimizerConfig)


@dataclass
class StepProblem:
    """One step's optimisation problem.

    Attributes:
        predict: p -> the `Prediction` of the step (with its `pattern` attached).
        p0: The planner's (heuristic) set (m,).
        lo, hi: The box of p (m,).
        labels: The parameters' names.
        gradient: The `GradientProvider` asked for (`--gradient analytic`), or None: forward
            differences through `predict` (`--gradient fd`).
        gradient_cost: What one gradient is charged in integrations (None: its count).
        parameterization: The set p belongs to (`parameterization_for` the step).
    """

    predict: Callable
    p0: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    labels: tuple[str, ...]
    gradient: GradientProvider | None
    gradient_cost: int | None
    parameterization: Parameterization | None = None


@dataclass
class OptimizedStep:
    pattern: StepPattern
    result: StepOptimization
    params_ref: dict
    params_opt: dict
    wall_time_s: float


class StepOptimizer:
    """Evaluates and optimises steps (module docstring).

    Args:
        law: The prediction's control law.
        walking, masses: The pattern generator's configuration and mass model.
        config: The options.
        clock: The wall clock of the budgets [s] (injected by tests that slow it down).

    Attributes:
        integration_costs: The measured cost of one integration, kept from step to step (the
            wall-clock budgets' estimate, :class:`optimizer.budget.CostRecord`).
    """

    def __init__(
        self,
        law: ControlLaw,
        walking: WalkingConfig,
        masses: MassModel,
        config: StepOptimizerConfig = StepOptimizerConfig(),
        clock: Callable[[], float] = time.perf_counter,
    ):
        self.config = config
        self.clock = clock
        self.integration_costs = CostRecord()
        self.walking = walking
        self.masses = masses
        self.predictor = Predictor(law, config.prediction)
        if config.gradient not in GRADIENTS:
            raise OptimizerError(
                f"unknown gradient '{config.gradient}'; available: {list(GRADIENTS)}"
            )
        self.sensitivity = (
            ForwardSensitivity(self.predictor) if config.gradient == "analytic" else None
        )
        self.param = make_parameterization(
            config.parameterization, walking, KinematicBounds.from_robot(law.model)
        )
        self.param_raised = FootPitchExtension(self.param)

    @property
    def law(self) -> ControlLaw:
        """The prediction's control law. Its ``collision`` model is the prediction's view of
        the obstacles: the episode puts moving obstacles there where they are when the step
        is planned (a snapshot; the prediction does not extrapolate their motion)."""
        return self.predictor.law

    def budget_s(self, step_time_s: float) -> float:
        """The wall-time budget of a step's planning [s]: `--budget`, else its step time."""
        return self.config.budget_s if self.config.budget_s is not None else step_time_s

    def budget(self, step_time_s: float, start_s: float, reserve_s: float = 0.0):
        """The budget of one step's planning: integrations counted (deterministic), or
        :meth:`budget_s` of wall time on :attr:`clock` from `start_s` (when the planning
        began, so that the search and pattern count), keeping `reserve_s` for what follows
        the optimisation."""
        if self.config.deterministic:
            return CountBudget(self.config.max_integrations)
        return WallClockBudget(
            self.budget_s(step_time_s),
            self.clock,
            start=start_s,
            costs=self.integration_costs,
            reserve_s=reserve_s,
        )

    def problem(self, q_ideal: np.ndarray, state: PatternState, plan: StepPlan) -> StepProblem:
        """The optimisation problem of the first step of `plan` from `state` (ideal model
        `q_ideal`): what :meth:`run` hands to `optimize`, also for `lola bench`."""
        step0, rest = plan.params[0], plan.params[1:]
        # the step's length: from the stance foot to the new foothold (the double support
        # the knees must reach), not the swing's lift-off-to-touch-down distance
        stance = state.feet[other_foot(step0.foothold.foot)]
        length = math.hypot(step0.foothold.x - stance.x, step0.foothold.y - stance.y)
        param = self.parameterization_for(step0)
        lo, hi = param.bounds(step0, length)

        def apply(p: np.ndarray):
            return param.apply(p, step0)

        def pattern_of(p: np.ndarray) -> StepPattern:
            return traj(state, (apply(p), *rest), self.walking, self.masses, stop_at_end=True)

        def predict(p: np.ndarray):
            pattern = pattern_of(p)
            pred = self.predictor.predict(q_ideal, pattern)
            pred.pattern = pattern
            return pred

        gradient, cost = None, None  # forward differences through predict, n integrations
        if self.sensitivity is not None:
            cost = ANALYTIC_GRADIENT_COST[self.param.name]
            if param is self.param:
                gradient = AnalyticGradient(self.sensitivity, q_ideal, pattern_of, apply)
            else:
                # eq. (15) for the base set, forward differences for pitch and toe-off
                gradient = MixedGradient(
                    self.sensitivity, q_ideal, pattern_of, apply, predict, self.param.n
                )
                cost += param.n - self.param.n
        return StepProblem(
            predict, param.initial(step0), lo, hi, param.labels, gradient, cost, param
        )

    def parameterization_for(self, step: StepParams):
        """The set optimised for `step`: the configured one, extended by the swing pitch and
        the toe-off (`FootPitchExtension`) on a step with a raised swing."""
        return self.param_raised if step.swing.raised else self.param

    def run(
        self, q_ideal: np.ndarray, state: PatternState, plan: StepPlan, budget
    ) -> OptimizedStep:
        """Evaluate and optimise the first step of `plan` from `state` (ideal model
        `q_ideal`) within `budget` (from :meth:`budget`; the replans of one step share it),
        with the gradient the configuration asks for."""
        t0 = time.perf_counter()
        prob = self.problem(q_ideal, state, plan)
        param = self.parameterization_for(plan.params[0])
        res = optimize(
            prob.predict,
            prob.p0,
            prob.lo,
            prob.hi,
            prob.labels,
            budget,
            self.config.descent,
            descend=self.config.optimize,
            reinitialise=self.config.optimize,
            gradient=prob.gradient,
            gradient_cost=prob.gradient_cost,
        )
        pattern = res.prediction_opt.pattern if self.config.optimize else plan.pattern
        return OptimizedStep(
            pattern=pattern,
            result=res,
            params_ref=param.as_dict(res.p_ref, plan.params[0]),
            params_opt=param.as_dict(
                res.p_opt if self.config.optimize else res.p_ref, plan.params[0]
            ),
            wall_time_s=time.perf_counter() - t0,
        )
