"""`lola bench`: speed of the method on the paper's simulation test case, beside the paper.

Runs `scenes/paper_simulation.toml` once (optimised, deterministic budgets) to get the
planning time of every step and the controller tick, then takes its stepping-over step (the
step whose predicted swing comes closest to an obstacle) and times, on the same machine in
the same run: one prediction of that step at 9 ms (T_int), and one gradient of its cost by
forward differences (n3, n7) and by the analytic sensitivities (n7), each built as the loop
builds it (`StepOptimizer.problem`) and as a ratio to T_int; the analytic n7 ratio is the
measurement behind `optimizer.gradient.ANALYTIC_GRADIENT_COST`, what the budget is charged
per analytic gradient (printed beside it). Medians over repeated calls. The paper's figures
(C++ on a 4-core i7-4770S): T_int
at most 50 ms without gradients, gradients 5 T_int, the whole planning within
T_step = 0.7-1.2 s. Then the A* planner's first plans and expansions and the real-time
factors (`scripts/bench_speed.py`), and the controller tick beside mink's `solve_ik` on the
same references (`scripts/bench_mink.py`; `mink_tick_us` is null without the `bench` extra),
and whether the descent converges inside the budget (`scripts/bench_budget_gain.py`).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from scripts.arguments import positive_int
from scripts.bench_budget_gain import budget_gain
from scripts.bench_mink import tick_comparison
from scripts.bench_speed import first_plans, real_time_factors
from scripts.exceptions import UsageError

PAPER = {
    "t_int_ms": "<= 50 (C++, i7-4770S @ 3.1 GHz, 4 cores)",
    "t_grad_over_t_int": "5",
    "plan": "within T_step = 700-1200 ms",
}


#: Untimed rounds of every call before the timed ones (caches, lazily built data).
WARM_UPS = 3


def _median_s(f, n: int) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def machine() -> dict:
    return {
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
    }


def bench_episode(scene, log=print, gradient: str = "fd"):
    """The optimised deterministic episode of `scene` (with the loop's `gradient`) and its
    stepping-over step (the step whose predicted swing comes closest to an obstacle). The
    episode's summary.json goes to a temporary folder: the bench's figures are its output."""
    import tempfile

    from optimizer.step_optimizer import StepOptimizerConfig
    from sim.episode import EpisodeOptions, run_episode

    log(f"running {scene.name} (optimised, deterministic) ...")
    with tempfile.TemporaryDirectory(prefix="lola_bench_") as tmp:
        result = run_episode(
            scene,
            EpisodeOptions(
                out_dir=Path(tmp) / scene.name,
                progress=False,
                record=False,
                optimizer=StepOptimizerConfig(deterministic=True, gradient=gradient),
            ),
        )
    details = [d for d in result.step_details if d.plan is not None and not d.plan.is_stop]
    if not details:
        raise UsageError(f"{scene.name}: the episode planned no step to benchmark; choose a "
                         "scene with a goal away from the start")  # fmt: skip
    over = stepping_over_step(details)
    log(f"stepping-over step: {over.index} (closest predicted distance "
        f"{1e3 * float(np.min(over.predicted_min_distance_m)):.1f} mm)")  # fmt: skip
    return result, over


def stepping_over_step(details):
    """The step whose predicted swing comes closest to an obstacle (of an episode's
    `step_details` with a plan)."""
    return min(details, key=lambda d: float(np.min(d.predicted_min_distance_m)))


def step_problem(scene, detail, parameterization: str, gradient: str):
    """The loop's optimisation problem of the episode's step `detail` (`StepOptimizer.problem`,
    with the gradient the loop would use for `--params parameterization --gradient
    gradient`) and its fresh control law."""
    from optimizer.step_optimizer import StepOptimizer, StepOptimizerConfig
    from planner.mass_model import mass_model_from_robot
    from planner.walking_pattern import WalkingConfig
    from robot.collision_model import CollisionModel
    from robot.control_law import ControlConfig, ControlLaw
    from robot.kinematics import load_pin_model

    model = load_pin_model()
    law = ControlLaw(ControlConfig(), model, collision=CollisionModel(model, scene))
    config = StepOptimizerConfig(parameterization=parameterization, gradient=gradient)
    opt = StepOptimizer(law, WalkingConfig(), mass_model_from_robot(model), config)
    return opt.problem(detail.q_start, detail.state, detail.plan), law


def active_pairs_at_closest(law, prediction) -> int:
    """Active pairs (all groups) at the prediction's closest moment."""
    i = int(np.argmin(np.minimum(prediction.min_env_distance_m, prediction.min_self_distance_m)))
    law.kinematics(prediction.q[i])
    d_a = law.config.activation_distance_m
    return law.collision.compute(
        prediction.q[i], law.data, active_distance_m=d_a, pairs="all"
    ).n_active


def time_gradients(scene, detail, repeats: int) -> tuple[float, dict, dict, int]:
    """T_int of the n3 prediction [s], the gradients' times [s] (fd n3, fd n7, analytic n3/n7,
    each as the loop builds it), their ratios to T_int and the active pairs at the closest
    moment. The calls are interleaved (one of each per repeat) and each ratio is the median
    of the repeats' ratios to the T_int measured next to them, so that a load that changes
    during the run shifts the times, not the ratios."""
    from optimizer.gradient import FiniteDifferenceGradient

    calls: dict = {}
    prob, law = step_problem(scene, detail, "n3", "fd")
    active = active_pairs_at_closest(law, prob.predict(prob.p0))
    calls["t_int"] = lambda prob=prob: prob.predict(prob.p0)
    for name, gradient in (("n3", "fd"), ("n7", "fd"), ("n3", "analytic"), ("n7", "analytic")):
        prob, _ = step_problem(scene, detail, name, gradient)
        c = prob.predict(prob.p0).cost
        g = prob.gradient if gradient == "analytic" else FiniteDifferenceGradient(prob.predict)
        calls[f"{gradient}_{name}"] = lambda g=g, prob=prob, c=c: g(prob.p0, c, prob.lo, prob.hi)
    times: dict = {k: [] for k in calls}
    for _ in range(WARM_UPS):
        for f in calls.values():
            f()
    for _ in range(repeats):
        for k, f in calls.items():
            times[k].append(_median_s(f, 1))
    t_int = np.array(times.pop("t_int"))
    t_grad = {k: float(np.median(v)) for k, v in times.items()}
    ratios = {k: float(np.median(np.array(v) / t_int)) for k, v in times.items()}
    return float(np.median(t_int)), t_grad, ratios, active


def largest_t_int(scene, details, repeats: int = 3) -> tuple[float, int]:
    """(largest T_int [s], its step) over every planned step of the episode's `details`:
    the median of `repeats` n3 predictions of each step's initial parameters, after one
    untimed call."""
    worst, worst_step = 0.0, -1
    for d in details:
        prob, _ = step_problem(scene, d, "n3", "fd")
        prob.predict(prob.p0)
        t = _median_s(lambda prob=prob: prob.predict(prob.p0), repeats)
        if t > worst:
            worst, worst_step = t, d.index
    return worst, worst_step


def run_bench(
    scene_name: str = "paper_simulation", repeats: int = 5, log=print, gradient: str = "fd"
) -> dict:
    """The figures of `lola bench` (module docstring) as a dict."""
    from optimizer.gradient import ANALYTIC_GRADIENT_COST
    from scenes import load_scene, resolve_scene

    scene = load_scene(resolve_scene(scene_name))
    result, over = bench_episode(scene, log, gradient)
    s = result.summary
    plan_ms = [1e3 * st["plan_time_s"] for st in s["steps"]]
    t_int, t_grad, ratios, active = time_gradients(scene, over, repeats)
    details = [d for d in result.step_details if d.plan is not None and not d.plan.is_stop]
    t_int_max, t_int_max_step = largest_t_int(scene, details)
    first_plan_ms, expansion_us = first_plans(log)
    rtf = real_time_factors(log)
    ticks = tick_comparison(log)
    gain = budget_gain(log=log)
    return {
        "scene": scene.name,
        "step": over.index,
        "t_int_ms": 1e3 * t_int,
        "t_int_max_ms": 1e3 * t_int_max,
        "t_int_max_step": t_int_max_step,
        "t_grad_ms": {k: 1e3 * v for k, v in t_grad.items()},
        "t_grad_over_t_int": ratios,
        "analytic_gradient_cost": ANALYTIC_GRADIENT_COST,
        "plan_ms": {"median": float(np.median(plan_ms)), "max": float(np.max(plan_ms))},
        "tick_us": s["metrics"]["tick_us_median"],
        "astar_expansion_us": expansion_us,
        "first_plan_ms": first_plan_ms,
        "rtf": rtf,
        "mink_tick_us": ticks["mink_tick_us"],
        "budget_gain_fraction": gain,
        "tick_comparison": ticks,
        "active_pairs": active,
        "machine": machine(),
        "paper": PAPER,
        "episode": {"stop_reason": s["stop_reason"], "collisions": len(s["collisions"])},
    }


def print_bench(b: dict, log=print) -> None:
    log(f"scene {b['scene']}, stepping-over step {b['step']}, active pairs {b['active_pairs']}")
    log(f"{'':28s}{'lola (Python)':>18s}   paper (C++)")
    log(f"{'T_int (9 ms steps) [ms]':28s}{b['t_int_ms']:18.1f}   {PAPER['t_int_ms']}")
    log(f"{'  largest over the steps [ms]':28s}{b['t_int_max_ms']:18.1f}   step "
        f"{b['t_int_max_step']}")  # fmt: skip
    for k, v in b["t_grad_ms"].items():
        ratio = b["t_grad_over_t_int"][k]
        paper = PAPER["t_grad_over_t_int"]
        log(f"{'gradient ' + k + ' [ms]':28s}{v:18.1f}   {ratio:.1f} T_int (paper: {paper} T_int)")
    for name, charge in b["analytic_gradient_cost"].items():
        log(f"{'analytic ' + name + ' charged':28s}{charge:18d}   integrations "
            f"(ANALYTIC_GRADIENT_COST, from analytic_{name} above)")  # fmt: skip
    plan = b["plan_ms"]
    log(f"{'planning per step [ms]':28s}{plan['median']:9.0f} median {plan['max']:.0f} max"
        f"   {PAPER['plan']}")  # fmt: skip
    log(f"{'controller tick [us]':28s}{b['tick_us']:18.1f}   1500 (cycle)")
    w = 36  # the labels of the planner's and the tick's figures
    log(f"{'A* expansion [us]':{w}s}{b['astar_expansion_us']:10.0f}   median over the first plans")
    for name, ms in b["first_plan_ms"].items():
        log(f"{'first plan ' + name + ' [ms]':{w}s}{ms:10.0f}")
    for key, value in b["rtf"].items():
        log(f"{'real-time factor ' + key.rsplit('_', 1)[0]:{w}s}{value:10.2f}   rtf.{key}")
    t = b["tick_comparison"]
    mink = "not installed" if t["mink_tick_us"] is None else f"{t['mink_tick_us']:.1f} us"
    log(f"{'tick ' + t['scene'] + ' [us]':{w}s}{t['tick_us']:10.1f}   mink solve_ik: {mink}")
    if t["tick_active_pair_p95_us"] is not None:
        log(f"{'  p95, an active pair [us]':{w}s}{t['tick_active_pair_p95_us']:10.1f}"
            f"   ({t['ticks_with_active_pair']} of {t['ticks']} ticks)")  # fmt: skip
    g = b["budget_gain_fraction"]
    shown = "-" if g["min"] is None else f"{g['min']:.3f}"
    median = "-" if g["median"] is None else f"{g['median']:.3f}"
    log(f"{'budget gain fraction (min)':{w}s}{shown:>10s}   over {g['steps_counted']} of "
        f"{g['steps']} steps, median {median}; {g['factor']:g}x budget, beside "
        f"{g['load']}")  # fmt: skip
    m = b["machine"]
    log(f"machine: {m['processor']}, {m['cpus']} CPUs, {m['platform']}, Python {m['python']}")


def add_bench_parser(sub) -> None:
    p = sub.add_parser("bench", help="time prediction, gradients, planning and the tick")
    p.add_argument("--json", help="also write the figures to this JSON file")
    p.add_argument("--scene", default="paper_simulation", help="scene (default paper_simulation)")
    p.add_argument("--repeats", type=positive_int, default=5, help="calls per median (default 5)")
    p.add_argument(
        "--gradient",
        choices=["fd", "analytic"],
        default="fd",
        help="the episode's gradient in the loop (as `lola run --gradient`; both are timed)",
    )
    p.set_defaults(func=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    b = run_bench(args.scene, args.repeats, gradient=args.gradient)
    print_bench(b)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(b, indent=2) + "\n")
    return 0
