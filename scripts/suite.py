"""`lola suite [SCENES...]`: every scene in every mode and seed, one table.

Each episode is a `lola run` without recording (unless ``--record``) into
``DIR/<scene>/<mode>/seed<k>/summary.json``. Modes:

- ``heuristic``: ``StepOptimizerConfig(optimize=False)``, the planner's swing parameters are
  predicted (feasibility and cost reported) and executed as planned;
- ``optimized``: ``StepOptimizerConfig(optimize=True)``, re-initialisation and descent.

``--deterministic`` sets ``deterministic=True`` in both (budgets counted in integrations
and A* expansions). Seeds: ``--seeds N`` runs seeds 0 .. N-1; without it each scene runs
once with its own seed. ``--workers N`` runs episodes in N processes
(`concurrent.futures.ProcessPoolExecutor`, "spawn" context; every worker sets
``MUJOCO_GL=egl`` unless it is set before importing MuJoCo); with one worker the episodes
run in this process, one after another.

``DIR/suite.json`` and ``DIR/suite.md`` hold one row per scene and mode:

- ``goal``: episodes with the expected outcome (the goal reached, or for a scene with
  ``expect = "unreachable"`` the stop reason "unreachable") out of the episodes run;
- ``fell``: episodes that ended with a fall; ``collisions``: collision entries summed over the
  episodes; ``collision_episodes``: episodes with at least one;
- ``min_clearance_m``: the smallest ``metrics.min_clearance_m`` over obstacles and seeds
  (None without obstacles);
- ``infeasible_ref_steps``: steps whose heuristic set was predicted infeasible
  (``feasible_ref`` False);
- ``mean_cost_ratio``: mean over all steps (all seeds) of ``cost_opt / cost_ref`` (V_opt /
  V_ref), optimized mode only; steps without a finite positive ``cost_ref`` are left out;
- ``plan_time_ms_median``, ``plan_time_ms_max``: the planning (and optimisation) wall time
  per step over all steps; ``budget_ratio_max``: the largest ``plan_time_s / step_time_s``
  over the walking steps (the budget is the step's own time; a step planned standing, the
  first plan, has its search's own limit and is left out);
- ``real_time_factor``: mean over the episodes of sim time over wall time.

An episode that cannot run (the scene does not load, or any exception inside the episode)
is recorded with ``"error": "<one line>"``; a row whose episodes all failed says
``error: <one line>``. Totals per mode: episodes run, goals (expected outcomes), falls,
collisions, episodes with a collision, errors.

The writers (:func:`aggregate`, :func:`suite_markdown`, :func:`write_suite`) take plain
episode records, so they can be used on stored or synthetic summaries.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path

from scripts.arguments import positive_int
from scripts.exceptions import UsageError

MODES = ("heuristic", "optimized")
FILES = {"json": "suite.json", "md": "suite.md"}


@dataclass(frozen=True)
class EpisodeJob:
    """One episode of the suite (picklable, for the worker processes).

    Attributes:
        scene: The scene's name (the row's label and the output folder's name).
        scene_path: The scene file.
        mode: One of :data:`MODES`.
        seed: The sensor-noise seed (the scene's own when ``--seeds`` is not given).
        out_dir: Where the episode writes summary.json.
        deterministic: Budgets in integrations/expansions, not wall time.
        record: Write recording.rrd.
    """

    scene: str
    scene_path: str
    mode: str
    seed: int
    out_dir: str
    deterministic: bool = False
    record: bool = False


def optimizer_config(mode: str, deterministic: bool):
    """The `StepOptimizerConfig` of a mode."""
    from optimizer.step_optimizer import StepOptimizerConfig

    if mode not in MODES:
        raise UsageError(f"unknown mode {mode!r}; valid modes: {list(MODES)}")
    return StepOptimizerConfig(optimize=mode == "optimized", deterministic=deterministic)


def one_line(err: BaseException) -> str:
    """An exception as one line: its type and the first line of its message."""
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__


def _worker_init() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")


def run_job(job: EpisodeJob) -> dict:
    """Run one episode; the record of :func:`aggregate` (never raises for a bad episode)."""
    _worker_init()
    record = {"scene": job.scene, "mode": job.mode, "seed": job.seed, "out_dir": job.out_dir}
    try:
        from dataclasses import replace

        from scenes import load_scene
        from sim.episode import EpisodeOptions, run_episode

        scene = replace(load_scene(job.scene_path), seed=job.seed)
        options = EpisodeOptions(
            out_dir=Path(job.out_dir),
            seed=job.seed,
            record=job.record,
            progress=False,
            optimizer=optimizer_config(job.mode, job.deterministic),
        )
        record["summary"] = run_episode(scene, options).summary
    except Exception as err:  # a bad episode is a row, not the end of the suite
        record["error"] = one_line(err)
    return record


# --------------------------------------------------------------------------------------
# Aggregation and writers


def episode_ok(summary: dict) -> bool:
    """The expected outcome: goal reached, or the unreachable stop when that is expected."""
    if summary.get("expect") == "unreachable":
        return summary.get("stop_reason") == "unreachable"
    return bool(summary.get("reached_goal"))


def _finite(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def aggregate_row(scene: str, mode: str, records: Sequence[dict]) -> dict:
    """One row of the table from the records of one scene and mode."""
    ok = [r["summary"] for r in records if "summary" in r]
    errors = [{"seed": r.get("seed"), "error": r["error"]} for r in records if "error" in r]
    steps = [s for summary in ok for s in summary.get("steps", [])]
    clearances = [
        v
        for summary in ok
        for v in summary.get("metrics", {}).get("min_clearance_m", {}).values()
        if _finite(v)
    ]
    plan_ms = [1e3 * s["plan_time_s"] for s in steps if _finite(s.get("plan_time_s"))]
    budget = [
        s["plan_time_s"] / s["step_time_s"]
        for s in steps
        if _finite(s.get("plan_time_s")) and _finite(s.get("step_time_s")) and s["step_time_s"] > 0
        and not s.get("standing")
    ]
    ratios = [
        s["cost_opt"] / s["cost_ref"]
        for s in steps
        if _finite(s.get("cost_ref")) and _finite(s.get("cost_opt")) and s["cost_ref"] > 0
    ]
    excess = [
        summary["metrics"]["joint_limit_excess_deg"]["deg"]
        for summary in ok
        if "joint_limit_excess_deg" in summary.get("metrics", {})
    ]
    rtf = [summary["metrics"]["real_time_factor"] for summary in ok if "metrics" in summary]
    rtf = [v for v in rtf if _finite(v)]
    expects = sorted({summary.get("expect", "reached") for summary in ok})
    return {
        "scene": scene,
        "mode": mode,
        "episodes": len(ok),
        "errors": errors,
        "expect": expects[0] if len(expects) == 1 else expects,
        "goal": sum(episode_ok(s) for s in ok),
        "reached_goal": sum(bool(s.get("reached_goal")) for s in ok),
        "stop_reasons": sorted({str(s.get("stop_reason")) for s in ok}),
        "fell": sum(bool(s.get("fell")) for s in ok),
        "collisions": sum(len(s.get("collisions", [])) for s in ok),
        "collision_episodes": sum(bool(s.get("collisions")) for s in ok),
        "min_clearance_m": min(clearances) if clearances else None,
        "steps": len(steps),
        "infeasible_ref_steps": sum(s.get("feasible_ref") is False for s in steps),
        "repaired_steps": sum(
            s.get("feasible_ref") is False and s.get("feasible_opt") is True for s in steps
        ),
        "executed_infeasible_steps": sum(s.get("feasible_opt") is False for s in steps),
        "joint_limit_excess_deg_max": max(excess) if excess else None,
        "mean_cost_ratio": statistics.fmean(ratios) if mode == "optimized" and ratios else None,
        "plan_time_ms_median": statistics.median(plan_ms) if plan_ms else None,
        "plan_time_ms_max": max(plan_ms) if plan_ms else None,
        "budget_ratio_max": max(budget) if budget else None,
        "real_time_factor": statistics.fmean(rtf) if rtf else None,
    }


def aggregate(records: Iterable[dict]) -> dict:
    """Rows per scene and mode (in the order first met) and totals per mode.

    Args:
        records: ``{"scene", "mode", "seed", "out_dir", "summary": summary.json}`` or with
            ``"error": "<one line>"`` instead of ``"summary"``.
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["scene"], r["mode"]), []).append(r)
    rows = [aggregate_row(scene, mode, rs) for (scene, mode), rs in groups.items()]
    totals = {}
    for mode in dict.fromkeys(r["mode"] for r in rows):
        mine = [r for r in rows if r["mode"] == mode]
        totals[mode] = {
            key: sum(r[key] for r in mine)
            for key in (
                "episodes",
                "goal",
                "fell",
                "collisions",
                "collision_episodes",
                "infeasible_ref_steps",
                "repaired_steps",
                "executed_infeasible_steps",
            )
        }
        excess = [
            r["joint_limit_excess_deg_max"]
            for r in mine
            if _finite(r.get("joint_limit_excess_deg_max"))
        ]
        totals[mode]["joint_limit_excess_deg_max"] = max(excess) if excess else None
        totals[mode]["errors"] = sum(len(r["errors"]) for r in mine)
    return {"rows": rows, "totals": totals}


def _num(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def suite_markdown(result: dict, title: str = "lola suite") -> str:
    """The table of :func:`aggregate` as Markdown."""
    head = (
        "| scene | mode | goal | fell | collisions (episodes) | min clearance [m] | "
        "infeasible heuristic steps | mean V_opt/V_ref | plan time median / max [ms] | "
        "max plan time / step time | real-time factor |"
    )
    lines = [f"# {title}", "", head, "|" + "---|" * 11]
    for r in result["rows"]:
        if r["errors"] and not r["episodes"]:
            first = r["errors"][0]["error"].replace("|", "\\|")
            more = f" (and {len(r['errors']) - 1} more)" if len(r["errors"]) > 1 else ""
            lines.append(f"| {r['scene']} | {r['mode']} | error: {first}{more} |" + " - |" * 8)
            continue
        goal = f"{r['goal']}/{r['episodes']}"
        if r["expect"] == "unreachable":
            goal += " (unreachable expected)"
        if r["errors"]:
            goal += f", {len(r['errors'])} error(s)"
        plan = f"{_num(r['plan_time_ms_median'], '.0f')} / {_num(r['plan_time_ms_max'], '.0f')}"
        cells = [
            r["scene"],
            r["mode"],
            goal,
            str(r["fell"]),
            f"{r['collisions']} ({r['collision_episodes']})",
            _num(r["min_clearance_m"], ".3f"),
            f"{r['infeasible_ref_steps']}/{r['steps']}",
            _num(r["mean_cost_ratio"], ".3f"),
            plan,
            _num(r["budget_ratio_max"], ".2f"),
            _num(r["real_time_factor"], ".2f"),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Totals per mode",
        "",
        "| mode | episodes | goals | falls | collisions | episodes with collision | errors | "
        "infeasible heuristic steps | repaired | executed infeasible | "
        "largest joint excess past its margined range [deg] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for mode, t in result["totals"].items():
        lines.append(
            f"| {mode} | {t['episodes']} | {t['goal']} | {t['fell']} | {t['collisions']} | "
            f"{t['collision_episodes']} | {t['errors']} | {t.get('infeasible_ref_steps', '-')} | "
            f"{t.get('repaired_steps', '-')} | {t.get('executed_infeasible_steps', '-')} | "
            f"{_num(t.get('joint_limit_excess_deg_max'), '.2f')} |"
        )
    errors = [(r, e) for r in result["rows"] for e in r["errors"]]
    if errors:
        lines += ["", "## Errors", ""]
        lines += [
            f"- {r['scene']} / {r['mode']} / seed {'-' if e['seed'] is None else e['seed']}: "
            f"{e['error']}"
            for r, e in errors
        ]
    lines += [
        "",
        "goal: episodes with the expected outcome out of those run. min clearance: over "
        "obstacles and seeds. mean V_opt/V_ref: optimized mode only. The step's budget is its "
        "own step time.",
    ]
    return "\n".join(lines) + "\n"


def write_suite(out_dir: Path, records: Sequence[dict], options: dict | None = None) -> dict:
    """Write ``suite.json`` and ``suite.md`` into ``out_dir``; returns the JSON content."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result = aggregate(records)
    episodes = []
    for r in records:
        e = {k: r[k] for k in ("scene", "mode", "seed", "out_dir") if k in r}
        if "summary" in r:
            s = r["summary"]
            e.update(
                {k: s.get(k) for k in ("reached_goal", "fell", "stop_reason", "expect")},
                ok=episode_ok(s),
                collisions=len(s.get("collisions", [])),
            )
        else:
            e["error"] = r["error"]
        episodes.append(e)
    content = {"options": options or {}, **result, "episodes": episodes}
    (out_dir / FILES["json"]).write_text(json.dumps(content, indent=2) + "\n")
    (out_dir / FILES["md"]).write_text(suite_markdown(result))
    return content


# --------------------------------------------------------------------------------------
# The command


def parse_modes(text: str) -> tuple[str, ...]:
    modes = tuple(dict.fromkeys(m.strip() for m in text.split(",") if m.strip()))
    bad = [m for m in modes if m not in MODES]
    if bad or not modes:
        raise UsageError(f"--modes: unknown mode(s) {bad or [text]}; valid modes: {list(MODES)}")
    return modes


def plan_jobs(
    scene_args: Sequence[str],
    modes: Sequence[str],
    seeds: int | None,
    out_dir: Path,
    deterministic: bool,
    record: bool,
) -> tuple[list[EpisodeJob], list[dict], list[str]]:
    """The episodes to run, error records for the scenes that do not load, and the scene
    names in the order given."""
    from scenes import SceneError, list_scenes, load_scene, resolve_scene

    args = list(scene_args) or [str(p) for p in list_scenes()]
    jobs, errors, names, order = [], [], {}, []
    for arg in args:
        try:
            path = resolve_scene(arg)
            scene = load_scene(path)
        except SceneError as err:
            name = Path(arg).stem or arg
            errors += [
                {"scene": name, "mode": m, "seed": None, "error": one_line(err)} for m in modes
            ]
            order.append(name)
            continue
        if scene.name in names and names[scene.name] != path.resolve():
            raise UsageError(
                f"two scenes are named {scene.name!r} ({names[scene.name]} and {path}); "
                "their outputs would share DIR/<scene>/"
            )
        if scene.name in names:
            continue
        names[scene.name] = path.resolve()
        order.append(scene.name)
        for mode in modes:
            for seed in range(seeds) if seeds else [scene.seed]:
                folder = out_dir / scene.name / mode / f"seed{seed}"
                jobs.append(
                    EpisodeJob(
                        scene.name, str(path), mode, seed, str(folder), deterministic, record
                    )
                )
    return jobs, errors, order


def run_jobs(jobs: Sequence[EpisodeJob], workers: int, progress: bool = True) -> list[dict]:
    """Run the episodes (in ``workers`` processes when more than one), in job order."""
    from tqdm import tqdm

    results: list[dict | None] = [None] * len(jobs)
    bar = tqdm(total=len(jobs), unit="episode", desc="suite", disable=not progress)
    if workers == 1:
        for i, job in enumerate(jobs):
            bar.set_postfix_str(f"{job.scene}/{job.mode}/seed{job.seed}")
            results[i] = run_job(job)
            bar.update()
    else:
        with ProcessPoolExecutor(
            max_workers=workers, mp_context=get_context("spawn"), initializer=_worker_init
        ) as pool:
            futures = {pool.submit(run_job, job): i for i, job in enumerate(jobs)}
            for future in as_completed(futures):
                i = futures[future]
                try:
                    results[i] = future.result()
                except Exception as err:  # e.g. a worker process died
                    job = jobs[i]
                    results[i] = {
                        "scene": job.scene,
                        "mode": job.mode,
                        "seed": job.seed,
                        "out_dir": job.out_dir,
                        "error": one_line(err),
                    }
                bar.update()
    bar.close()
    return [r for r in results if r is not None]


def run_suite(
    scene_args: Sequence[str],
    out_dir: Path,
    modes: Sequence[str] = MODES,
    seeds: int | None = None,
    workers: int = 1,
    deterministic: bool = False,
    record: bool = False,
    progress: bool = True,
) -> dict:
    """Run the suite and write suite.json and suite.md (module docstring)."""
    out_dir = Path(out_dir)
    t0 = time.perf_counter()
    jobs, errors, order = plan_jobs(scene_args, modes, seeds, out_dir, deterministic, record)
    records = errors + run_jobs(jobs, workers, progress)
    rank = {name: i for i, name in enumerate(dict.fromkeys(order))}
    records.sort(key=lambda r: (rank[r["scene"]], list(modes).index(r["mode"])))
    options = {
        "scenes": list(scene_args),
        "modes": list(modes),
        "seeds": seeds,
        "workers": workers,
        "deterministic": deterministic,
        "record": record,
        "jobs": [asdict(j) for j in jobs],
        "wall_time_s": round(time.perf_counter() - t0, 3),
    }
    return write_suite(out_dir, records, options)


def add_suite_parser(sub) -> None:
    p = sub.add_parser("suite", help="run scenes in every mode and seed, write one table")
    p.add_argument(
        "scenes",
        metavar="SCENES",
        nargs="*",
        help="scene files or names from scenes/ (default: every shipped scene)",
    )
    p.add_argument(
        "--modes",
        default=",".join(MODES),
        help=f"comma-separated modes out of {', '.join(MODES)} (default: both)",
    )
    p.add_argument(
        "--seeds",
        type=positive_int,
        metavar="N",
        help="run seeds 0 .. N-1 (default: one episode with the scene's own seed)",
    )
    p.add_argument(
        "--workers", type=positive_int, default=1, help="episodes in parallel processes (default 1)"
    )
    p.add_argument(
        "--deterministic",
        action="store_true",
        help="budgets counted in integrations/expansions, not time",
    )
    p.add_argument("--record", action="store_true", help="also write each recording.rrd")
    p.add_argument("--out", default="outputs/suite", help="output folder (default outputs/suite)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_suite)


def cmd_suite(args: argparse.Namespace) -> int:
    modes = parse_modes(args.modes)
    out = Path(args.out)
    content = run_suite(
        args.scenes,
        out,
        modes=modes,
        seeds=args.seeds,
        workers=args.workers,
        deterministic=args.deterministic,
        record=args.record,
        progress=not args.quiet,
    )
    for mode, t in content["totals"].items():
        print(
            f"{mode}: {t['goal']}/{t['episodes']} goals, {t['fell']} falls, "
            f"{t['collisions']} collisions in {t['collision_episodes']} episodes, "
            f"{t['errors']} errors"
        )
    print(f"wrote {out / FILES['md']} and {out / FILES['json']}")
    return 0
