"""Does the descent converge inside the step's budget? (issue 14 item 5, `budget_gain_fraction`)

For every step of the courses (each run once, optimised with deterministic budgets, for the
steps' states), the step's optimisation is run again from the same state (ideal model,
pattern state, plan) with wall-clock budgets: the step's real one (its step time less what
the planning unit took before the optimisation; a step planned standing has all of it) and
:data:`FACTOR` times that. Where the large budget lowers the cost V by at least
:data:`MIN_GAIN` of the heuristic set's, the step's fraction is
(V_ref - V_real) / (V_ref - V_large): how much of what more time would find the real budget
finds. While it runs, a second episode (`lola run slalom`, real-time budgets) runs beside it
in another process, as the two-episode load of item 6, unless ``--no-load``.

Run: ``python scripts/bench_budget_gain.py [--scenes NAME ...] [--no-load]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scripts.arguments import OneLineParser, run_script  # noqa: E402

#: The courses of item 5: the paper's two and the step-over courses.
SCENES = (
    "paper_simulation",
    "paper_experiment",
    "step_over_two_bars",
    "step_over_high_bar",
    "step_over_deep_block",
)
#: How much larger the reference budget is.
FACTOR = 20.0
#: The least reduction of V by the large budget, as a fraction of V_ref, for a step to count.
MIN_GAIN = 0.05
#: The episode that loads the other core.
LOAD_SCENE = "slalom"


class Load:
    """`lola run LOAD_SCENE` (real-time budgets) over and over in another process."""

    def __init__(self, out: Path) -> None:
        loop = (
            f"while true; do {sys.executable} -m scripts.cli run {LOAD_SCENE} --quiet "
            f"--out {out}/load >/dev/null 2>&1; done"
        )
        self.process = subprocess.Popen(["bash", "-c", loop], cwd=ROOT, start_new_session=True)

    def stop(self) -> None:
        import os
        import signal

        os.killpg(self.process.pid, signal.SIGTERM)
        self.process.wait()


def step_costs(scene, detail, budget_s: float) -> tuple[float, float, bool]:
    """(V of the heuristic set, V of the chosen set, feasible) of the step `detail` optimised
    again from its state within `budget_s` of wall time."""
    from optimizer.budget import WallClockBudget
    from optimizer.step_optimizer import StepOptimizer, StepOptimizerConfig
    from planner.mass_model import mass_model_from_robot
    from planner.walking_pattern import WalkingConfig
    from robot.collision_model import CollisionModel
    from robot.control_law import ControlConfig, ControlLaw
    from robot.kinematics import load_pin_model

    model = load_pin_model()
    law = ControlLaw(ControlConfig(), model, collision=CollisionModel(model, scene))
    opt = StepOptimizer(law, WalkingConfig(), mass_model_from_robot(model), StepOptimizerConfig())
    r = opt.run(detail.q_start, detail.state, detail.plan, WallClockBudget(budget_s)).result
    return r.cost_ref, r.cost_opt, r.feasible_opt


def scene_fractions(name: str, log=print) -> list[dict]:
    """One row per step of `name` (module docstring), with its fraction where it counts."""
    from optimizer.step_optimizer import StepOptimizerConfig
    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    scene = load_scene(resolve_scene(name))
    with tempfile.TemporaryDirectory(prefix="lola_gain_") as tmp:
        options = EpisodeOptions(
            out_dir=Path(tmp), progress=False, record=False,
            optimizer=StepOptimizerConfig(deterministic=True),
        )  # fmt: skip
        result = run_episode(scene, options)
    rows = []
    standing = {st["index"]: st["standing"] for st in result.summary["steps"]}
    for d in result.step_details:
        plan = d.plan
        # a step planned standing has its whole budget after the search (sim.planning_budget)
        budget_s = plan.params[0].step_time_s
        if not standing.get(d.index, False):
            # (none left: only the step's reference prediction, as in the loop)
            budget_s = max(budget_s - plan.plan_time_s, 1e-6)
        v_ref, v_real, ok_real = step_costs(scene, d, budget_s)
        _, v_large, ok_large = step_costs(scene, d, FACTOR * budget_s)
        row = {"scene": name, "step": d.index, "budget_s": budget_s, "v_ref": v_ref,
               "v_real": v_real, "v_large": v_large, "fraction": None}  # fmt: skip
        gain = v_ref - v_large
        if ok_large and gain >= MIN_GAIN * abs(v_ref):
            row["fraction"] = (v_ref - v_real) / gain if ok_real else 0.0
        rows.append(row)
        shown = "-" if row["fraction"] is None else f"{row['fraction']:.3f}"
        log(f"{name} step {d.index}: budget {budget_s:.3f} s, V_ref {v_ref:.4g}, "
            f"V_real {v_real:.4g}, V_{FACTOR:g}x {v_large:.4g}, fraction {shown}")  # fmt: skip
    return rows


def budget_gain(scenes=SCENES, load: bool = True, log=print) -> dict:
    """`budget_gain_fraction`: the fractions' minimum and median over the steps that count,
    their number and the steps looked at."""
    rows: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="lola_gain_load_") as tmp:
        background = Load(Path(tmp)) if load else None
        try:
            time.sleep(2.0 if load else 0.0)  # the load episode under way
            for name in scenes:
                rows += scene_fractions(name, log)
        finally:
            if background is not None:
                background.stop()
    counted = [r["fraction"] for r in rows if r["fraction"] is not None]
    return {
        "min": float(np.min(counted)) if counted else None,
        "median": float(np.median(counted)) if counted else None,
        "steps_counted": len(counted),
        "steps": len(rows),
        "factor": FACTOR,
        "load": LOAD_SCENE if load else None,
        "scenes": list(scenes),
    }


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="bench_budget_gain.py", description=__doc__.split("\n")[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES), metavar="NAME",
                        help="courses (default: " + " ".join(SCENES) + ")")  # fmt: skip
    parser.add_argument("--no-load", action="store_true", help="no second episode beside it")
    return parser


def _main(args: argparse.Namespace) -> int:
    from scenes import resolve_scene

    for name in args.scenes:
        resolve_scene(name)  # bad names fail before anything runs
    out = budget_gain(tuple(args.scenes), load=not args.no_load)
    print(f"budget_gain_fraction: min {out['min']}, median {out['median']} over "
          f"{out['steps_counted']} of {out['steps']} steps (large budget {FACTOR:g}x, "
          f"load: {out['load']})")  # fmt: skip
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_script(build_parser(), _main, argv)


if __name__ == "__main__":
    sys.exit(main())
