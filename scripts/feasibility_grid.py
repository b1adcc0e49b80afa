"""Why is a step infeasible? Predict one step of an episode over a grid of (dz, dy, H).

    python scripts/feasibility_grid.py SCENE [--step N] [--dz ...] [--dy ...] [--H ...]

Runs SCENE's heuristic episode (``--no-optimize``, deterministic budgets), takes step N
(default: the step whose heuristic set came closest to an obstacle among those predicted
infeasible, else the closest), and predicts that step, from the planned state the episode
started it from, for every n3 set (dz, dy, H) of the grid. Prints per set the verdict, the
joint that went furthest past its range (less the controller's margin) and by how much, and
the closest predicted obstacle distance; then how many sets are feasible. The sets are
clipped to the n3 bounds of the step, as the optimiser clips them.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from pathlib import Path

import numpy as np


def _floats(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}"
        ) from None


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", help="a scene file, or a scene name from scenes/")
    ap.add_argument("--step", type=int, default=None, help="step index (default: see above)")
    ap.add_argument("--dz", type=_floats, default=_floats("0.12,0.16,0.2,0.24,0.28"))
    ap.add_argument("--dy", type=_floats, default=_floats("-0.3,-0.15,0,0.15,0.3"))
    ap.add_argument("--H", type=_floats, default=_floats("0.8,0.84,0.88"))
    ap.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder of the heuristic episode's summary.json (default outputs/feasibility_grid/"
        "<scene>)",
    )
    return ap.parse_args(argv)


def _chosen_step(scene, step: int | None, out_dir: Path | None = None):
    """(index, StepDetail) of the step to look at from the scene's heuristic episode (its
    summary.json into `out_dir`, default outputs/feasibility_grid/<scene>), or a one-line
    problem (no step planned, no such step)."""
    from optimizer.step_optimizer import StepOptimizerConfig
    from sim.episode import EpisodeOptions, run_episode

    result = run_episode(
        scene,
        EpisodeOptions(
            out_dir=out_dir or Path("outputs") / "feasibility_grid" / scene.name,
            progress=False,
            record=False,
            optimizer=StepOptimizerConfig(optimize=False, deterministic=True),
        ),
    )
    details = {d.index: d for d in result.step_details if d.plan is not None}
    steps = {s["index"]: s for s in result.summary["steps"]}
    if not details:
        return f"{scene.name}: the episode planned no step"
    if step is None:
        infeasible = [i for i in details if steps[i].get("feasible_ref") is False] or list(details)
        index = min(infeasible, key=lambda i: float(np.min(details[i].predicted_min_distance_m)))
    elif step in details:
        index = step
    else:
        return f"no step {step}; steps: 0..{max(details)}"
    return index, details[index]


def _print_grid(scene, index: int, d, args: argparse.Namespace) -> None:
    """Predict step `index` (its StepDetail `d`) for every set of the grid; print each."""
    from optimizer.parameterization import KinematicBounds, make_parameterization
    from optimizer.prediction import Predictor
    from planner.footstep_plan import other_foot
    from planner.mass_model import mass_model_from_robot
    from planner.walking_pattern import WalkingConfig, traj
    from robot.collision_model import CollisionModel
    from robot.control_law import ControlConfig, ControlLaw
    from robot.kinematics import load_pin_model

    step0, rest = d.plan.params[0], d.plan.params[1:]
    stance = d.state.feet[other_foot(step0.foothold.foot)]
    length = math.hypot(step0.foothold.x - stance.x, step0.foothold.y - stance.y)
    model = load_pin_model()
    law = ControlLaw(ControlConfig(), model, collision=CollisionModel(model, scene))
    predictor = Predictor(law)
    walking, masses = WalkingConfig(), mass_model_from_robot(model)
    param = make_parameterization("n3", walking, KinematicBounds.from_robot(model))
    lo, hi = param.bounds(step0, length)
    names = predictor.active_joint_names

    def evaluate(p: np.ndarray):
        pattern = traj(d.state, (param.apply(p, step0), *rest), walking, masses, stop_at_end=True)
        pred = predictor.predict(d.q_start, pattern)
        excess = predictor.joint_excess_rad(pred.q)
        j = int(np.argmax(excess))
        return pred, names[j], math.degrees(float(excess[j]))

    f = step0.foothold
    print(
        f"{scene.name} step {index}: {f.foot} foot to ({f.x:.3f}, {f.y:.3f}), step length "
        f"{length:.3f} m, heuristic {param.as_dict(np.clip(param.initial(step0), lo, hi), step0)}"
    )
    print(f"n3 bounds: lo {np.round(lo, 3).tolist()}, hi {np.round(hi, 3).tolist()}")
    pred, joint, excess = evaluate(np.clip(param.initial(step0), lo, hi))
    print(
        f"heuristic set: {pred.reason}, cost {pred.cost:.2f}, worst joint {joint} "
        f"{excess:+.1f} deg past its limit, closest obstacle "
        f"{float(np.min(pred.min_env_distance_m)):.4f} m"
    )
    print(f"{'dz':>6s} {'dy':>7s} {'H':>6s}  {'verdict':12s} {'cost':>9s}  worst joint (deg past)")
    feasible, total = 0, 0
    for dz, dy, h in itertools.product(args.dz, args.dy, args.H):
        p = np.clip(np.array([dz, dy, h]), lo, hi)
        pred, joint, excess = evaluate(p)
        total += 1
        feasible += pred.feasible
        closest = float(np.min(pred.min_env_distance_m))
        print(
            f"{p[0]:6.3f} {p[1]:+7.3f} {p[2]:6.3f}  {pred.reason:12s} {pred.cost:9.2f}  "
            f"{joint} {excess:+.1f}, closest obstacle {closest:.4f} m"
        )
    print(f"feasible: {feasible} of {total} sets")


def main(argv: list[str] | None = None) -> int:
    args = _arguments(argv)
    from scripts.arguments import scene_or_report

    scene = scene_or_report(args.scene)
    if scene is None:
        return 2
    chosen = _chosen_step(scene, args.step, args.out)
    if isinstance(chosen, str):
        print(f"error: {chosen}", file=sys.stderr)
        return 2
    _print_grid(scene, *chosen, args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
