"""The optimiser's entry point in the loop: evaluate and optimise the next step's p_opt.

Called by the episode after the planning unit: it predicts the planner's (heuristic) set,
repairs it when infeasible, improves it by gradient descent within the budget (unless the
mode is `heuristic`, `lola run --no-optimize`, where only the prediction runs), and returns
the pattern of the chosen set.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from optimizer.budget import CountBudget, WallClockBudget
from optimizer.gradient import GRADIENTS
from optimizer.optimize_step import OptimizerConfig, StepOptimization, optimize
from optimizer.parameterization import KinematicBounds, make_parameterization
from optimizer.prediction import PredictionConfig, Predictor
from optimizer.sensitivity import ForwardSensitivity
from planner.footstep_plan import other_foot
from planner.planning_unit import StepPlan
from planner.walking_pattern import MassModel, PatternState, StepPattern, WalkingConfig, traj
from robot.control_law import ControlLaw

#: What one analytic gradient (eq. 15) costs, in integrations of the step, for the budget's
#: look-ahead and the deterministic count: the sensitivity pass took 3-11 T_int when it was
#: measured (n3/n7, flat and over a bar).
ANALYTIC_GRADIENT_COST = 6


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
class OptimizedStep:
    pattern: StepPattern
    result: StepOptimization
    params_ref: dict
    params_opt: dict
    wall_time_s: float


class StepOptimizer:
    def __init__(
        self,
        law: ControlLaw,
        walking: WalkingConfig,
        masses: MassModel,
        config: StepOptimizerConfig = StepOptimizerConfig(),
    ):
        self.config = config
        self.walking = walking
        self.masses = masses
        self.predictor = Predictor(law, config.prediction)
        if config.gradient not in GRADIENTS:
            raise ValueError(f"unknown gradient '{config.gradient}'; available: {list(GRADIENTS)}")
        self.sensitivity = (
            ForwardSensitivity(self.predictor) if config.gradient == "analytic" else None
        )
        self.param = make_parameterization(
            config.parameterization, walking, KinematicBounds.from_robot(law.model)
        )

    @property
    def law(self) -> ControlLaw:
        """The prediction's control law. Its ``collision`` model is the prediction's view of
        the obstacles: the episode puts moving obstacles there where they are when the step
        is planned (a snapshot; the prediction does not extrapolate their motion)."""
        return self.predictor.law

    def budget(self, step_time_s: float, already_used_s: float):
        if self.config.deterministic:
            return CountBudget(self.config.max_integrations)
        seconds = self.config.budget_s if self.config.budget_s is not None else step_time_s
        return WallClockBudget(max(seconds - already_used_s, 1e-3))

    def run(
        self, q_ideal: np.ndarray, state: PatternState, plan: StepPlan, budget
    ) -> OptimizedStep:
        """Evaluate and optimise the first step of `plan` from `state` (ideal model
        `q_ideal`) within `budget` (from :meth:`budget`; the replans of one step share it)."""
        t0 = time.perf_counter()
        step0, rest = plan.params[0], plan.params[1:]
        # the step's length: from the stance foot to the new foothold (the double support
        # the knees must reach), not the swing's lift-off-to-touch-down distance
        stance = state.feet[other_foot(step0.foothold.foot)]
        length = math.hypot(step0.foothold.x - stance.x, step0.foothold.y - stance.y)
        lo, hi = self.param.bounds(step0, length)

        def predict(p: np.ndarray):
            params = (self.param.apply(p, step0), *rest)
            pattern = traj(state, params, self.walking, self.masses, stop_at_end=True)
            pred = self.predictor.predict(q_ideal, pattern)
            pred.pattern = pattern
            return pred

        res = optimize(
            predict,
            self.param.initial(step0),
            lo,
            hi,
            self.param.labels,
            budget,
            self.config.descent,
            descend=self.config.optimize,
            reinitialise=self.config.optimize,
        )
        pattern = res.prediction_opt.pattern if self.config.optimize else plan.pattern
        return OptimizedStep(
            pattern=pattern,
            result=res,
            params_ref=self.param.as_dict(res.p_ref),
            params_opt=self.param.as_dict(res.p_opt if self.config.optimize else res.p_ref),
            wall_time_s=time.perf_counter() - t0,
        )
