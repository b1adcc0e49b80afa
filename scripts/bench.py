"""`lola bench`: speed of the method on the paper's simulation test case, beside the paper.

Runs `scenes/paper_simulation.toml` once (optimised, deterministic budgets) to get the
planning time of every step and the controller tick, then takes its stepping-over step (the
step whose predicted swing comes closest to an obstacle) and times, on the same machine in
the same run: one prediction of that step at 9 ms (T_int), and one gradient of its cost by
forward differences (n3, n7) and by the analytic sensitivities (n7), each as a ratio to
T_int. Medians over repeated calls. The paper's figures (C++ on a 4-core i7-4770S): T_int
at most 50 ms without gradients, gradients 5 T_int, the whole planning within
T_step = 0.7-1.2 s.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

PAPER = {
    "t_int_ms": "<= 50 (C++, i7-4770S @ 3.1 GHz, 4 cores)",
    "t_grad_over_t_int": "5",
    "plan": "within T_step = 700-1200 ms",
}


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


def run_bench(scene_name: str = "paper_simulation", repeats: int = 5, log=print) -> dict:
    from optimizer.gradient import AnalyticGradient, FiniteDifferenceGradient
    from optimizer.parameterization import KinematicBounds, make_parameterization
    from optimizer.prediction import Predictor
    from optimizer.sensitivity import ForwardSensitivity
    from optimizer.step_optimizer import StepOptimizerConfig
    from planner.mass_model import mass_model_from_robot
    from planner.walking_pattern import WalkingConfig, traj
    from robot.collision_model import CollisionModel
    from robot.control_law import ControlConfig, ControlLaw
    from robot.kinematics import load_pin_model
    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    scene = load_scene(resolve_scene(scene_name))
    out = Path("outputs") / "bench" / scene.name
    log(f"running {scene.name} (optimised, deterministic) ...")
    result = run_episode(
        scene,
        EpisodeOptions(
            out_dir=out,
            progress=False,
            record=False,
            optimizer=StepOptimizerConfig(deterministic=True),
        ),
    )
    s = result.summary
    plan_ms = [1e3 * st["plan_time_s"] for st in s["steps"]]
    details = [d for d in result.step_details if d.plan is not None and not d.plan.is_stop]
    if not details:
        raise RuntimeError(f"{scene.name}: the episode planned no step to benchmark")
    over = min(details, key=lambda d: float(np.min(d.predicted_min_distance_m)))
    log(f"stepping-over step: {over.index} (closest predicted distance "
        f"{1e3 * float(np.min(over.predicted_min_distance_m)):.1f} mm)")  # fmt: skip

    model = load_pin_model()
    law = ControlLaw(ControlConfig(), model, collision=CollisionModel(model, scene))
    predictor = Predictor(law)
    state, plan, q0 = over.state, over.plan, over.q_start
    step0, rest = plan.params[0], plan.params[1:]
    stance = state.feet["right" if step0.foothold.foot == "left" else "left"]
    length = float(np.hypot(step0.foothold.x - stance.x, step0.foothold.y - stance.y))

    walking, masses = WalkingConfig(), mass_model_from_robot(model)
    bounds = KinematicBounds.from_robot(model)
    out_json: dict = {"scene": scene.name, "step": over.index}
    t_grad: dict = {}
    active = 0
    for name in ("n3", "n7"):
        param = make_parameterization(name, walking, bounds)
        p = param.initial(step0)
        lo, hi = param.bounds(step0, length)

        def apply(x, param=param):
            return param.apply(x, step0)

        def pattern_of(x, apply=apply):
            return traj(state, (apply(x), *rest), walking, masses, stop_at_end=True)

        def predict(x, pattern_of=pattern_of):
            return predictor.predict(q0, pattern_of(x))

        pred = predict(p)
        if name == "n3":
            t_int = _median_s(lambda p=p: predict(p), repeats)
            # active pairs at the closest moment of the prediction
            i = int(np.argmin(np.minimum(pred.min_env_distance_m, pred.min_self_distance_m)))
            law.kinematics(pred.q[i])
            res = law.collision.compute(
                pred.q[i], law.data, active_distance_m=law.config.activation_distance_m, pairs="all"
            )
            active = res.n_active
        fd = FiniteDifferenceGradient(predict)
        t_grad[f"fd_{name}"] = _median_s(
            lambda fd=fd, p=p, c=pred.cost, lo=lo, hi=hi: fd(p, c, lo, hi), repeats
        )
        if name == "n7":
            grad = AnalyticGradient(ForwardSensitivity(predictor), q0, pattern_of, apply)
            t_grad["analytic_n7"] = _median_s(
                lambda grad=grad, p=p, c=pred.cost, lo=lo, hi=hi: grad(p, c, lo, hi), repeats
            )
    out_json.update(
        {
            "t_int_ms": 1e3 * t_int,
            "t_grad_ms": {k: 1e3 * v for k, v in t_grad.items()},
            "t_grad_over_t_int": {k: v / t_int for k, v in t_grad.items()},
            "plan_ms": {"median": float(np.median(plan_ms)), "max": float(np.max(plan_ms))},
            "tick_us": s["metrics"]["tick_us_median"],
            "active_pairs": active,
            "machine": machine(),
            "paper": PAPER,
            "episode": {"stop_reason": s["stop_reason"], "collisions": len(s["collisions"])},
        }
    )
    return out_json


def print_bench(b: dict, log=print) -> None:
    log(f"scene {b['scene']}, stepping-over step {b['step']}, active pairs {b['active_pairs']}")
    log(f"{'':28s}{'lola (Python)':>18s}   paper (C++)")
    log(f"{'T_int (9 ms steps) [ms]':28s}{b['t_int_ms']:18.1f}   {PAPER['t_int_ms']}")
    for k, v in b["t_grad_ms"].items():
        ratio = b["t_grad_over_t_int"][k]
        paper = PAPER["t_grad_over_t_int"]
        log(f"{'gradient ' + k + ' [ms]':28s}{v:18.1f}   {ratio:.1f} T_int (paper: {paper} T_int)")
    plan = b["plan_ms"]
    log(f"{'planning per step [ms]':28s}{plan['median']:9.0f} median {plan['max']:.0f} max"
        f"   {PAPER['plan']}")  # fmt: skip
    log(f"{'controller tick [us]':28s}{b['tick_us']:18.1f}   1500 (cycle)")
    m = b["machine"]
    log(f"machine: {m['processor']}, {m['cpus']} CPUs, {m['platform']}, Python {m['python']}")


def add_bench_parser(sub) -> None:
    p = sub.add_parser("bench", help="time prediction, gradients, planning and the tick")
    p.add_argument("--json", help="also write the figures to this JSON file")
    p.add_argument("--scene", default="paper_simulation", help="scene (default paper_simulation)")
    p.add_argument("--repeats", type=int, default=5, help="calls per median (default 5)")
    p.set_defaults(func=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    b = run_bench(args.scene, args.repeats)
    print_bench(b)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(b, indent=2) + "\n")
    return 0
