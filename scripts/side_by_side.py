"""Two episodes at once on this machine, real-time budgets: does any walking step's planning
overrun its budget (issue 14 item 6)?

Each scene runs optimised (wall-clock budgets, no recording) in its own process, both at
the same time; then, per episode, the largest `plan_time_s / budget_s` over the walking
steps, `metrics.budget_overruns` and the median descent iterations per walking step.
``--descent-to-budget`` sets the descent's tolerances to zero (`rel_tol`, `step_tol`), so
that it iterates until its budget or its 20 iterations instead of stopping where it has
converged (after about 2 iterations by default): the load under which the budget must hold.

Run: ``python scripts/side_by_side.py [SCENE SCENE] [--descent-to-budget]`` (default
``paper_experiment slalom``); the exit code is 1 if a step overran.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen, as the lola command
ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scripts.arguments import OneLineParser, run_script  # noqa: E402

DEFAULT_SCENES = ("paper_experiment", "slalom")


def optimizer_config(descent_to_budget: bool):
    """The episodes' `StepOptimizerConfig`: the defaults, or the descent's tolerances zero."""
    from optimizer.optimize_step import OptimizerConfig
    from optimizer.step_optimizer import StepOptimizerConfig

    if not descent_to_budget:
        return StepOptimizerConfig()
    return StepOptimizerConfig(descent=OptimizerConfig(rel_tol=0.0, step_tol=0.0))


def run_one(scene_name: str, out_dir: str, descent_to_budget: bool) -> None:
    """One episode (the child process's work)."""
    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    options = EpisodeOptions(out_dir=Path(out_dir), progress=False, record=False,
                             optimizer=optimizer_config(descent_to_budget))  # fmt: skip
    run_episode(load_scene(resolve_scene(scene_name)), options)


def budget_figures(summary: dict) -> dict:
    """Largest plan/budget ratio, overruns and median iterations of an episode's walking steps."""
    steps = [s for s in summary["steps"] if not s.get("standing") and s.get("budget_s")]
    ratios = [s["plan_time_s"] / s["budget_s"] for s in steps]
    return {
        "stop_reason": summary["stop_reason"],
        "walking_steps": len(steps),
        "max_plan_over_budget": max(ratios) if ratios else None,
        "budget_overruns": summary["metrics"]["budget_overruns"],
        "median_iterations": float(np.median([s["iterations"] for s in steps])) if steps else None,
    }


def _main(args: argparse.Namespace) -> int:
    from scenes import resolve_scene

    for name in args.scenes:
        resolve_scene(name)  # bad names fail before anything runs
    with tempfile.TemporaryDirectory(prefix="lola_side_by_side_") as tmp:
        outs = [Path(tmp) / f"{i}_{name}" for i, name in enumerate(args.scenes)]
        flag = ["--descent-to-budget"] if args.descent_to_budget else []
        procs = [
            subprocess.Popen([sys.executable, __file__, "--child", name, str(out), *flag])
            for name, out in zip(args.scenes, outs, strict=True)
        ]
        if any(p.wait() != 0 for p in procs):
            print("side_by_side.py: an episode failed", file=sys.stderr)
            return 1
        overran = False
        for name, out in zip(args.scenes, outs, strict=True):
            f = budget_figures(json.loads((out / "summary.json").read_text()))
            overran |= f["budget_overruns"] > 0
            print(f"{name}: {f['stop_reason']}, {f['walking_steps']} walking steps, largest "
                  f"plan_time_s / budget_s {f['max_plan_over_budget']:.3f}, budget_overruns "
                  f"{f['budget_overruns']}, median descent iterations "
                  f"{f['median_iterations']:g}")  # fmt: skip
    return 1 if overran else 0


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="side_by_side.py", description=__doc__.split("\n")[0])
    parser.add_argument("scenes", nargs="*", default=list(DEFAULT_SCENES), metavar="SCENE",
                        help="two scenes (default: paper_experiment slalom)")  # fmt: skip
    parser.add_argument(
        "--descent-to-budget",
        action="store_true",
        help="the descent's tolerances zero: it iterates until its budget",
    )
    parser.add_argument("--child", nargs=2, metavar=("SCENE", "OUT"), help=argparse.SUPPRESS)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.child:
        run_one(*args.child, args.descent_to_budget)
        return 0
    if len(args.scenes) != 2:
        parser.error(f"give two scenes, got {len(args.scenes)}")
    return run_script(parser, _main, argv)


if __name__ == "__main__":
    sys.exit(main())
