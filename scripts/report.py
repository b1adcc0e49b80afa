"""`lola report SCENE --out DIR`: the paper's figures 4, 6, 7 and table 10 for one scene.

Three episodes are run, each into its own folder under DIR (summary.json, no recording):

- ``n7``: prediction and optimisation with the seven control-point parameters;
- ``n3``: prediction and optimisation with the reduced set (dz, dy, H);
- ``heuristic``: ``optimize=False``, the planner's parameters are only predicted and then
  executed (the same for n3 and n7, so it is run once, with the n3 labels).

and then written into DIR:

- ``fig4_swing.png``: vertical swing-foot path z(t) of the stepping-over step, heuristic
  set (solid grey) and chosen set (n7 solid, n3 dashed);
- ``fig6_steps.png``: the executed footholds of the n3 episode from above, obstacles in
  orange, left soles blue, right soles green, numbered by step index;
- ``fig7_costs.png``: cost over iterations of the stepping-over step and its neighbours,
  n7 (left panel) and n3 (right panel);
- ``fig10_table.md``: per step of the n3 episode dz and H of the heuristic and the chosen
  set, V_ref and V_opt, and the mean V_opt / V_ref;
- ``report.json``: the numbers behind the figures and the summaries' paths.

The stepping-over step of an episode is the step with the largest heuristic vertical swing
parameter (n3: ``dz``; n7: the largest of the three ``vertical`` control points), that is
the step for which the planner raised the foot over an obstacle. Ties (all steps at the
default height, as when the planner does not raise the foot) go to the step whose heuristic
swing sole path passes horizontally closest to an obstacle's outline (zero: over it), then
to the smallest predicted obstacle distance of the chosen set, then to the highest V_ref,
then to the earliest step.

An episode that fails (the robot falls, collides, misses the goal) still gets its figures;
the table's header says so. The figure and table writers (:mod:`scripts.report_figures`)
take any object with ``.summary`` (the summary dict) and ``.step_details`` (a list of
`sim.episode.StepDetail` or look-alikes, `ReportInput`), so they can be used on stored or
synthetic results.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from scripts.arguments import non_negative_int, positive_int
from scripts.exceptions import UsageError

VARIANTS = ("n7", "n3", "heuristic")

FILES = {
    "fig4": "fig4_swing.png",
    "fig6": "fig6_steps.png",
    "fig7": "fig7_costs.png",
    "fig10": "fig10_table.md",
    "report": "report.json",
}


@dataclass
class ReportInput:
    """An `EpisodeResult` look-alike: what the writers read of a result."""

    summary: dict
    step_details: list = field(default_factory=list)
    out_dir: Path | None = None


# --- the report -----------------------------------------------------------------------------


def _json_safe(obj):
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_report(out_dir: Path, results: Mapping[str, Any], scene=None) -> dict:
    """Write the figures, the table and report.json from results keyed by variant.

    Args:
        out_dir: The folder to write into (exists).
        results: ``{"n7": ..., "n3": ..., "heuristic": ...}``; "n3" is required, the others
            may be missing or None.
        scene: The `scenes.Scene` (obstacles, start, name); None: no obstacles drawn.

    Returns:
        The report dict (also written to report.json).
    """
    from scripts import report_figures as figures

    out_dir = Path(out_dir)
    n3, n7, heur = results["n3"], results.get("n7"), results.get("heuristic")
    name = scene.name if scene is not None else n3.summary.get("scene", "")
    obstacles = tuple(scene.obstacles) if scene is not None else ()
    files = {k: out_dir / v for k, v in FILES.items()}
    report: dict[str, Any] = {"scene": name, "step_rule": figures.STEP_RULE, "episodes": {}}
    for variant, r in results.items():
        if r is None:
            continue
        s = r.summary
        out = r.out_dir
        report["episodes"][variant] = {
            "summary": str(Path(out) / "summary.json") if out is not None else None,
            "outcome": figures.outcome(s),
            "failed": figures.failed(s),
            "fell": bool(s.get("fell")),
            "reached_goal": bool(s.get("reached_goal")),
            "stop_reason": s.get("stop_reason"),
            "collisions": len(s.get("collisions") or []),
            "steps": len(s.get("steps") or []),
            "stepping_over_step": figures.stepping_over_step(r, obstacles),
            "cost_ref": [figures.finite(st.get("cost_ref")) for st in s.get("steps", [])],
            "cost_opt": [figures.finite(st.get("cost_opt")) for st in s.get("steps", [])],
        }
    report["fig4"] = figures.plot_fig4(files["fig4"], n7, n3, name, obstacles)
    report["fig6"] = figures.plot_fig6(
        files["fig6"],
        n3,
        obstacles=obstacles,
        start=scene.start if scene is not None else None,
        scene_name=name,
    )
    report["fig7"] = figures.plot_fig7(files["fig7"], {"n7": n7, "n3": n3}, name, obstacles)
    report["fig10"] = figures.write_fig10_table(files["fig10"], n3, name, "n3", baseline=heur)
    report["files"] = {k: str(v) for k, v in files.items()}
    files["report"].write_text(json.dumps(_json_safe(report), indent=2) + "\n")
    return report


def variant_config(variant: str, deterministic: bool, max_integrations: int, gradient: str = "fd"):
    from optimizer.step_optimizer import StepOptimizerConfig

    if variant == "heuristic":
        return StepOptimizerConfig(
            optimize=False,
            parameterization="n3",
            deterministic=deterministic,
            max_integrations=max_integrations,
        )
    return StepOptimizerConfig(
        optimize=True,
        parameterization=variant,
        deterministic=deterministic,
        max_integrations=max_integrations,
        gradient=gradient,
    )


def run_report(
    scene,
    out_dir: Path,
    *,
    deterministic: bool = False,
    seed: int | None = None,
    max_integrations: int = 40,
    time_limit_s: float | None = None,
    log=print,
    gradient: str = "fd",
) -> dict:
    """Run the three episodes of `scene` into out_dir/<variant>/ and write the report."""
    from scripts.report_figures import outcome
    from sim.episode import EpisodeOptions, run_episode

    if seed is not None:
        scene = replace(scene, seed=seed)
    results = {}
    for variant in VARIANTS:
        options = EpisodeOptions(
            out_dir=Path(out_dir) / variant,
            seed=seed,
            progress=False,
            record=False,
            time_limit_s=time_limit_s,
            optimizer=variant_config(variant, deterministic, max_integrations, gradient),
        )
        result = run_episode(scene, options)
        if log is not None:
            log(
                f"  {variant}: {outcome(result.summary)}, {len(result.summary['steps'])} steps, "
                f"wall {result.summary['wall_time_s']:.1f} s"
            )
        results[variant] = result
    return write_report(Path(out_dir), results, scene)


# --- command line ----------------------------------------------------------------------------


def add_report_parser(subparsers) -> argparse.ArgumentParser:
    """Add `lola report` to the `lola` sub-command parsers."""
    p = subparsers.add_parser(
        "report",
        help="run n7, n3 and heuristic episodes and write the paper's Fig. 4, 6, 7 and 10",
    )
    p.add_argument("scene", metavar="SCENE", help="a scene file, or a scene name from scenes/")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--seed", type=non_negative_int, help="overrides the scene's seed")
    p.add_argument(
        "--deterministic",
        action="store_true",
        help="budgets counted in integrations, not time: reproducible on any machine",
    )
    p.add_argument(
        "--max-integrations",
        type=positive_int,
        default=40,
        metavar="N",
        help="integrations per step in --deterministic mode (default 40)",
    )
    p.add_argument(
        "--gradient",
        choices=["fd", "analytic"],
        default="fd",
        help="gradient of the optimised variants' descent (as `lola run --gradient`)",
    )
    p.set_defaults(func=cmd_report)
    return p


def cmd_report(args: argparse.Namespace) -> int:
    from scenes import load_scene, resolve_scene

    scene = load_scene(resolve_scene(args.scene))  # SceneError: one line, exit 2
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out must be a folder, but '{out}' is an existing file")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".lola_report_write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as err:
        reason = err.strerror or err
        raise UsageError(f"--out: cannot write into folder '{out}': {reason}") from None
    print(f"lola report: scene '{scene.name}' into {out}")
    report = run_report(
        scene,
        out,
        deterministic=args.deterministic,
        seed=args.seed,
        max_integrations=args.max_integrations,
        gradient=args.gradient,
    )
    ratio = report["fig10"]["mean_V_opt_over_V_ref"]
    print(f"mean V_opt/V_ref (n3): {'–' if ratio is None else f'{ratio:.3f}'}")
    for path in report["files"].values():
        print(f"  {path}")
    return 0
