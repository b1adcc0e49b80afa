"""Planning one step before it is executed: footsteps, pattern, prediction, optimisation.

What the planning sees: the goal and speed of the commands applied so far
(`sim.commands`), and in a scene with moving obstacles a snapshot of the obstacles where
they are at that sim time (not extrapolated over the step), given to the footstep planner
and to the prediction's collision model. The planning unit plans the next steps and the
pattern (eq. 9); unless switched off, the step optimiser predicts the first step with the
full kinematic model and optimises its parameters (dz, dy, H) within the step's one budget
(the A* and pattern already spent, the optimisation and the replans; how the search leaves
room for what follows it: `sim.planning_budget`). When no feasible set
is found, the planner is asked again (at most :data:`MAX_REPLANS` times) with the step
excluded; an alternative is adopted only if its foot gets no farther from the goal
(:data:`MIN_REPLAN_PROGRESS_M`). A step for which still no feasible set is found is not
executed (in the optimised mode): the robot stops safely where it stands, the step's record
goes to summary.json's `rejected_steps` and the episode ends unreachable ("no_feasible_step") unless
a command or a moving obstacle may change that. The heuristic mode executes every step as
planned (it is the baseline the optimiser is compared with). The step's record goes to
summary.json's `steps`, its detail to `EpisodeResult.step_details`, and its plan,
footholds, prediction and numbers to the recording.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from optimizer.replan import optimise_with_replans
from planner.footstep_plan import Foothold, other_foot
from planner.walking_pattern import PatternState, StepPattern
from scenes import Pose2D
from sim.episode_setup import EpisodeSetup
from sim.planning_budget import NO_TIME_TO_SEARCH, SEARCH_RAN_OUT
from sim.recording_steps import step_scalars, step_text
from sim.summary import EpisodeTrace

#: How often the planner is asked again for a step whose parameters cannot be repaired.
MAX_REPLANS = 2
#: A replanned step is adopted only if it brings its foot at least this much nearer the goal
#: (0: no farther from it). A feasible alternative that does not turn back beats stopping:
#: in front of a 0.15 m bar whose step over from the stance foot was infeasible, the
#: alternative that moves the swing foot 0.1 m on and steps over from there reached the
#: goal, where 0.25 m had stopped the robot; a robot that only dithers is stopped by the
#: progress watch (`sim.progress`).
MIN_REPLAN_PROGRESS_M = 0.0
#: The stop's reason when a step has no feasible set (summary.json's stop_message names it).
NO_FEASIBLE_STEP = "no_feasible_step"


@dataclass
class StepDetail:
    """In-memory detail of one step (for reports and plots; not part of summary.json)."""

    index: int
    swing_foot: str
    t_s: np.ndarray  # (n,) prediction grid [s]
    swing_ref_m: np.ndarray  # (n, 3) swing sole path of the heuristic set (planned)
    swing_opt_m: np.ndarray  # (n, 3) swing sole path of the chosen set (planned)
    predicted_soles_m: np.ndarray  # (n - 1, 2, 3) predicted soles of the chosen set
    predicted_min_distance_m: np.ndarray  # (n - 1,) predicted closest obstacle distance
    cost_history: list[float]
    q_start: np.ndarray | None = None  # ideal model at the step's start (pinocchio q)
    state: object = None  # the PatternState the step was planned from
    plan: object = None  # the planning unit's StepPlan
    pattern_opt: object = None  # the chosen set's StepPattern (the executed one)
    swing_pitch_ref_rad: np.ndarray | None = None  # (n,) swing foot pitch, heuristic set
    swing_pitch_opt_rad: np.ndarray | None = None  # (n,) swing foot pitch, chosen set


def _progress_m(feet: dict, foothold: Foothold, goal: Pose2D) -> float:
    """How much closer to the goal the foot gets with this foothold [m]."""
    before = feet[foothold.foot]
    return math.hypot(goal.x - before.x, goal.y - before.y) - math.hypot(
        goal.x - foothold.x, goal.y - foothold.y
    )


def plan_step(
    setup: EpisodeSetup,
    trace: EpisodeTrace,
    state: PatternState,
    swing_foot: str,
    goal: Pose2D,
    step_index: int,
    standing: bool = False,
    status: Callable[[str], None] = lambda phase: None,
) -> tuple[object, StepPattern]:
    """Plan the next step from `state` (the planned state at the step boundary) towards
    `goal`, swinging `swing_foot`; record it. `standing`: the robot stands (no step is
    executing: the first plan, or the first after a stop; `sim.planning_budget`). `status`
    is told each phase (the progress bar, `sim.run_progress`; the caller names a standing
    plan's search). Returns
    the planning unit's StepPlan (a stop pattern when the plan has no step) and the pattern
    to execute."""
    footsteps, data, budget = setup.footsteps, setup.data, setup.planning_budget
    if setup.motion.active:
        # a snapshot at planning time, not extrapolated over the step
        footsteps.update_obstacles(setup.motion.snapshot(float(data.time)))
        if setup.step_optimizer is not None:
            setup.motion.move(data, float(data.time), (setup.step_optimizer.law.collision,))
    t_planning = budget.clock()
    if not standing:
        status(f"planning step {step_index}")
    limit = None
    if not standing and footsteps.replan_search_s > 0:
        # the reference prediction of the step must still fit after the search
        predictions = 0 if setup.step_optimizer is None else 1
        limit = budget.search_limit_s(t_planning, budget.shortest_step_s, predictions)
    plan = _plan(setup, state, swing_foot, goal, limit)
    if plan.footsteps.reason == "limit":
        plan = _ran_out(setup, state, plan, standing, limit)
    stats = footsteps.last_stats  # the search of the plan executed
    pattern = plan.pattern
    if not plan.is_stop:
        f = plan.params[0].foothold
        record = {
            "index": step_index,
            "swing_foot": f.foot,
            "target": [f.x, f.y, f.z, f.yaw],
            "step_time_s": plan.params[0].step_time_s,
            "plan_time_s": plan.plan_time_s,
            "standing": standing,
            "params_ref": plan.params[0].swing.as_dict(),
        }
        if setup.step_optimizer is not None:
            # standing, no step is executing: the optimisation has the whole budget
            start = budget.clock() if standing else t_planning
            optimising = setup.options.optimizer.optimize
            status(f"{'optimising' if optimising else 'predicting'} step {step_index}")
            chosen, pattern = _optimise_step(
                setup, trace, plan, state, swing_foot, goal, step_index, record, t_planning,
                start, status,
            )  # fmt: skip
            if chosen is not plan:
                plan, stats = chosen, footsteps.last_stats
        _finish_record(setup, record, stats, pattern)
        optimised = setup.step_optimizer is not None and setup.options.optimizer.optimize
        if optimised and record.get("feasible_opt") is False:
            # a step predicted to fail is not a step to take: stop where the robot stands
            trace.rejected_steps.append(record)
            plan = setup.unit.stop(state, NO_FEASIBLE_STEP)
            pattern = plan.pattern
        else:
            trace.steps.append(record)
    if setup.recorder is not None:
        _log_plan(setup.recorder, step_index, plan, pattern)
    return plan, pattern


def _optimise_step(
    setup: EpisodeSetup,
    trace: EpisodeTrace,
    plan,
    state: PatternState,
    swing_foot: str,
    goal: Pose2D,
    step_index: int,
    record: dict,
    t_planning: float,
    start_s: float,
    status: Callable[[str], None],
) -> tuple[object, StepPattern]:
    """Predict and optimise the step of `plan`, replanning while it stays infeasible (module
    docstring); completes `record` and adds the step's detail to `trace`. Returns the plan
    executed (`plan` or an adopted alternative) and its optimised pattern. `t_planning`:
    when the step's planning began, `start_s`: when its budget did (`sim.planning_budget`)."""
    footsteps, step_optimizer = setup.footsteps, setup.step_optimizer
    controller, planning = setup.controller, setup.planning_budget
    foot = plan.params[0].foothold.foot
    # one budget for all of the step's planning: the A* and pattern already spent, this
    # optimisation and the replans below; the finish (recording) is kept free
    step_time_s = plan.params[0].step_time_s
    step_budget = step_optimizer.budget(step_time_s, start_s, planning.finish.worst_s())
    searches = footsteps.replan_search_s > 0  # 0: bounded by a count, no time limit

    def replan(asked):
        status(f"re-planning step {step_index}")
        footsteps.exclude((state.feet[other_foot(foot)], asked.params[0].foothold))
        limit = None
        if searches:  # the alternative's two predictions must still fit after its search
            limit = planning.search_limit_s(start_s, step_optimizer.budget_s(step_time_s), 2)
        alternative = _plan(setup, state, swing_foot, goal, limit)
        if alternative.is_stop or alternative.params[0].foothold.foot != foot:
            return None
        return alternative

    def optimise(p):
        return step_optimizer.run(controller.q, state, p, step_budget)

    def adopt(p):
        # a shuffle in place would only meet the same obstacle again next step
        return _progress_m(state.feet, p.params[0].foothold, goal) >= MIN_REPLAN_PROGRESS_M

    outcome = optimise_with_replans(
        plan,
        optimise,
        replan,
        adopt,
        step_budget,
        footsteps.replan_search_s + planning.pattern.worst_s(),
        MAX_REPLANS,
        enabled=setup.options.optimizer.optimize and footsteps.supports_exclusions,
    )
    if outcome.plan is not plan:
        plan = outcome.plan
        f = plan.params[0].foothold
        record["target"] = [f.x, f.y, f.z, f.yaw]
        record["step_time_s"] = plan.params[0].step_time_s
    if outcome.replans:
        # exclusions hold for this step's question only; when nothing feasible was found the
        # original (best predicted) set is executed
        footsteps.clear_exclusions()
    record["replans"] = outcome.replans
    t_optimised = planning.clock()
    opt = outcome.opt
    detail = _step_detail(step_index, plan, state, opt.result, controller.q.copy())
    trace.step_details.append(detail)
    if setup.recorder is not None:
        _log_prediction(setup.recorder, step_index, opt)
    t_end = planning.clock()
    planning.finish.add(t_end - t_optimised)
    record.update(_optimisation_fields(opt, t_end - t_planning))
    return plan, opt.pattern


def _ran_out(setup: EpisodeSetup, state: PatternState, plan, standing: bool, limit):
    """The plan when the search ran out without reaching the goal (and the committed plan
    no longer held): never its partial plan. Walking: stop and search on standing from the
    real stance with the first plan's bound (`NO_TIME_TO_SEARCH` when the budget left no
    time to find any step, else `SEARCH_RAN_OUT`). Standing: the stop that ends the episode
    `search_limit` (the footstep reason "limit", `sim.end_conditions`), or, while obstacles
    move, after which the robot stands and searches again with the same bound. (An
    optimiser's replan, a question for one step with the infeasible transition excluded,
    may still be a partial plan: only its first step is walked, `_optimise_step`.)"""
    # the next (standing) search has the first plan's bound; the committed plan did not
    # hold (the search would have kept it), a new search finds it again if it holds later
    setup.footsteps.forget_plan()
    if standing:
        return setup.unit.stop(state, "limit")
    short = limit is not None and plan.is_stop
    return setup.unit.stop(state, NO_TIME_TO_SEARCH if short else SEARCH_RAN_OUT)


def _plan(setup: EpisodeSetup, state: PatternState, swing_foot: str, goal: Pose2D, limit):
    """The planning unit's plan with the search limited to `limit` [s] (None: the
    planner's own limits); its pattern's cost goes to the planning budget."""
    plan = setup.unit.plan(state, swing_foot, goal, search_time_s=limit)
    stats = setup.footsteps.last_stats
    search_s = 0.0 if stats is None else stats.elapsed_s
    setup.planning_budget.planned(plan.plan_time_s, search_s, limit)
    return plan


def _log_prediction(recorder, step_index: int, opt) -> None:
    """The chosen set's prediction and the cost history in the recording."""
    r = opt.result
    p = r.prediction_opt
    recorder.log_prediction(
        opt.pattern.t_start_s, step_index, p.t_s, p.com_m, p.soles_m, p.min_env_distance_m,
        r.cost_history,
    )  # fmt: skip


def _optimisation_fields(opt, plan_time_s: float) -> dict:
    """A step record's fields from its optimisation `opt` (`optimizer.step_optimizer.
    OptimizedStep`); `plan_time_s`: the wall time of the step's planning [s]."""
    r = opt.result
    return {
        # all of the step's planning: A*, pattern, prediction, optimisation, and the
        # replans asked for it
        "plan_time_s": plan_time_s,
        "params_ref": opt.params_ref,
        "params_opt": opt.params_opt,
        "cost_ref": r.cost_ref,
        "cost_opt": r.cost_opt,
        # eq. (3)'s unweighted sums: qd, joint_limit (H_jl), collision (H_coll)
        "cost_terms_ref": _terms(r.prediction_ref),
        "cost_terms_opt": _terms(r.prediction_opt),
        "iterations": r.iterations,
        "accepted_steps": r.accepted_steps,
        "feasible_ref": r.feasible_ref,
        "reason_ref": r.reason_ref,
        "feasible_opt": r.feasible_opt,
        "reason_opt": r.reason_opt,
        "reinit": r.reinit,
        "predict_time_s": r.predict_time_s,
        "integrations": r.integrations,
        "cost_history": r.cost_history,
    }


def _terms(prediction) -> dict:
    """A prediction's cost terms as plain floats (summary.json)."""
    return {k: float(v) for k, v in prediction.cost_terms.items()}


def _step_detail(step_index: int, plan, state: PatternState, r, q_start: np.ndarray) -> StepDetail:
    """The detail of an optimised step from the optimiser's result `r`."""
    f = plan.params[0].foothold
    k = ("left", "right").index(f.foot)
    t_pred = r.prediction_opt.t_s
    ref, opt = r.prediction_ref.pattern.sample(t_pred), r.prediction_opt.pattern.sample(t_pred)
    return StepDetail(
        index=step_index,
        swing_foot=f.foot,
        t_s=t_pred,
        swing_ref_m=ref.foot_pos_m[:, k],
        swing_opt_m=opt.foot_pos_m[:, k],
        predicted_soles_m=r.prediction_opt.soles_m,
        predicted_min_distance_m=r.prediction_opt.min_env_distance_m,
        cost_history=list(r.cost_history),
        q_start=q_start,
        state=state,
        plan=plan,
        pattern_opt=r.prediction_opt.pattern,
        swing_pitch_ref_rad=ref.foot_pitch_rad[:, k],
        swing_pitch_opt_rad=opt.foot_pitch_rad[:, k],
    )


def _finish_record(setup: EpisodeSetup, record: dict, stats, pattern: StepPattern) -> None:
    """The search's numbers and the budget in the step's record; the step in the recording."""
    if stats is not None:
        record["search_expansions"] = stats.expansions
        record["search_committed"] = stats.committed
    optimizer = setup.options.optimizer
    if optimizer is not None and optimizer.budget_s is not None:
        record["budget_s"] = optimizer.budget_s
    else:
        record["budget_s"] = record["step_time_s"]
    if setup.recorder is not None:
        setup.recorder.log_step(
            record["index"], pattern.t_start_s, step_text(record), step_scalars(record)
        )


def _log_plan(recorder, step_index: int, plan, pattern: StepPattern) -> None:
    """The pattern's planned trajectories over its horizon and the plan's footholds."""
    hs = pattern.horizon_samples()
    recorder.log_plan(
        pattern.t_start_s,
        step_index,
        hs.t_s,
        hs.com_pos_m,
        hs.foot_pos_m[:, 0],
        hs.foot_pos_m[:, 1],
        hs.cop_m,
    )
    recorder.log_footsteps(pattern.t_start_s, list(plan.footsteps.footholds))
