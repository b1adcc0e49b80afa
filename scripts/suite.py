"""`lola suite [SCENES...]`: every scene in every mode, combination and seed, one table.

Each episode is a `lola run` without recording (unless ``--record``) into
``DIR/<scene>/<combination>/seed<k>/summary.json``; the combination is the mode, with
``--grid KEY=V1,V2`` the mode and one value per key (`scripts.suite_grid`). Modes:

- ``heuristic``: ``StepOptimizerConfig(optimize=False)``, the planner's swing parameters are
  predicted (feasibility and cost reported) and executed as planned;
- ``optimized``: ``StepOptimizerConfig(optimize=True)``, re-initialisation and descent.

``--deterministic`` sets ``deterministic=True`` in both (budgets counted in integrations
and A* expansions). Seeds: ``--seeds N`` runs seeds 0 .. N-1; without it each scene runs
once with its own seed. ``--engine local`` (default) runs the episodes in ``--workers N``
processes (in this process with one); ``--engine ray [--address ADDR]`` runs each as a Ray
task (`scripts.suite_engines`). Every finished episode is written at once into
``DIR/episodes/<scene>__<combination>__<seed>.json`` (`scripts.suite_episode`);
``--resume`` skips those that match exactly; Ctrl-C writes suite.json and suite.md of the
episodes finished so far (``options.interrupted``) and exits 130.

``DIR/suite.json`` and ``DIR/suite.md`` hold one row per scene and combination, grouped by
combination:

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
- ``real_time_factor``: mean over the episodes of sim time over wall time;
- ``over_budget_seeds``: the episodes with a walking step planned for longer than its
  budget (the combination's ``budget``, else the step's own time).

An episode that cannot run (the scene does not load, or any exception inside the episode)
is recorded with ``"error": "<one line>"``; a row whose episodes all failed says
``error: <one line>``. A worker that dies is retried once, then its episode is an error
row. Totals per combination: episodes run, goals (expected outcomes), falls,
collisions, episodes with a collision, errors.

The writers (:func:`aggregate`, :func:`suite_markdown`, :func:`write_suite`) take plain
episode records, so they can be used on stored or synthetic summaries.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict
from pathlib import Path

from scripts.arguments import positive_float, positive_int
from scripts.exceptions import UsageError
from scripts.suite_engines import ENGINES, run_local, run_ray
from scripts.suite_episode import (
    MODES,
    EpisodeJob,
    episode_key,
    file_sha256,
    finished_record,
    one_line,
    optimizer_config,
    project_commit,
    run_job,
    write_episode,
)
from scripts.suite_grid import combination_name, combinations, parse_grid

__all__ = [
    "MODES",
    "EpisodeJob",
    "aggregate",
    "optimizer_config",
    "one_line",
    "run_job",
    "run_suite",
    "suite_markdown",
    "write_suite",
]
FILES = {"json": "suite.json", "md": "suite.md"}


# --------------------------------------------------------------------------------------
# Aggregation and writers


def episode_ok(summary: dict) -> bool:
    """The expected outcome: goal reached, or the unreachable stop when that is expected."""
    if summary.get("expect") == "unreachable":
        return summary.get("stop_reason") == "unreachable"
    return bool(summary.get("reached_goal"))


def _finite(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def over_budget(summary: dict, budget_s: float | None) -> tuple[float | None, bool]:
    """(the largest plan time of the episode's walking steps [s], did a walking step plan
    longer than its budget?): `budget_s` [s], or the step's own time when None. The first
    plan, made standing, has its search's own limit and is left out."""
    worst, over = None, False
    for s in summary.get("steps", []):
        if s.get("standing") or not _finite(s.get("plan_time_s")):
            continue
        limit = budget_s if budget_s is not None else s.get("step_time_s")
        worst = s["plan_time_s"] if worst is None else max(worst, s["plan_time_s"])
        over = over or (_finite(limit) and s["plan_time_s"] > limit)
    return worst, over


def _budget(record: dict) -> float | None:
    value = record.get("grid", {}).get("budget")
    return float(value) if _finite(value) else None


def aggregate_row(scene: str, combination: str, records: Sequence[dict]) -> dict:
    """One row of the table from the records of one scene and combination."""
    mode = records[0]["mode"]
    ok = [r["summary"] for r in records if "summary" in r]
    flagged = [
        r.get("seed")
        for r in records
        if "summary" in r and over_budget(r["summary"], _budget(r))[1]
    ]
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
        "combination": combination,
        "grid": records[0].get("grid", {}),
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
        "over_budget_seeds": flagged,
    }


def aggregate(records: Iterable[dict]) -> dict:
    """Rows per scene and combination (in the order first met) and totals per combination.

    Args:
        records: ``{"scene", "mode", "combination", "grid", "seed", "out_dir", "summary":
            summary.json}`` or with ``"error": "<one line>"`` instead of ``"summary"``
            (without ``combination``, the mode is the combination).
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["scene"], r.get("combination", r["mode"])), []).append(r)
    rows = [aggregate_row(scene, comb, rs) for (scene, comb), rs in groups.items()]
    totals = {}
    for comb in dict.fromkeys(r["combination"] for r in rows):
        mine = [r for r in rows if r["combination"] == comb]
        totals[comb] = {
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
        totals[comb]["joint_limit_excess_deg_max"] = max(excess) if excess else None
        totals[comb]["errors"] = sum(len(r["errors"]) for r in mine)
        totals[comb]["over_budget"] = sum(len(r["over_budget_seeds"]) for r in mine)
    return {"rows": rows, "totals": totals}


def _num(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def suite_markdown(result: dict, title: str = "lola suite", note: str = "") -> str:
    """The table of :func:`aggregate` as Markdown, the rows grouped by combination; `note`:
    a line under the title (e.g. that the suite was interrupted)."""
    head = (
        "| scene | combination | goal | fell | collisions (episodes) | min clearance [m] | "
        "infeasible heuristic steps | mean V_opt/V_ref | plan time median / max [ms] | "
        "max plan time / step time | real-time factor | over budget |"
    )
    lines = [f"# {title}", ""] + ([note, ""] if note else []) + [head, "|" + "---|" * 12]
    for r in sorted(result["rows"], key=lambda r: list(result["totals"]).index(r["combination"])):
        if r["errors"] and not r["episodes"]:
            first = r["errors"][0]["error"].replace("|", "\\|")
            more = f" (and {len(r['errors']) - 1} more)" if len(r["errors"]) > 1 else ""
            lines.append(
                f"| {r['scene']} | {r['combination']} | error: {first}{more} |" + " - |" * 9
            )
            continue
        goal = f"{r['goal']}/{r['episodes']}"
        if r["expect"] == "unreachable":
            goal += " (unreachable expected)"
        if r["errors"]:
            goal += f", {len(r['errors'])} error(s)"
        plan = f"{_num(r['plan_time_ms_median'], '.0f')} / {_num(r['plan_time_ms_max'], '.0f')}"
        flagged = r["over_budget_seeds"]
        cells = [
            r["scene"],
            r["combination"],
            goal,
            str(r["fell"]),
            f"{r['collisions']} ({r['collision_episodes']})",
            _num(r["min_clearance_m"], ".3f"),
            f"{r['infeasible_ref_steps']}/{r['steps']}",
            _num(r["mean_cost_ratio"], ".3f"),
            plan,
            _num(r["budget_ratio_max"], ".2f"),
            _num(r["real_time_factor"], ".2f"),
            f"**{len(flagged)}** (seed {', '.join(map(str, flagged))})" if flagged else "0",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Totals per combination",
        "",
        "| combination | episodes | goals | falls | collisions | episodes with collision | "
        "errors | infeasible heuristic steps | repaired | executed infeasible | "
        "largest joint excess past its margined range [deg] | over budget |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for comb, t in result["totals"].items():
        lines.append(
            f"| {comb} | {t['episodes']} | {t['goal']} | {t['fell']} | {t['collisions']} | "
            f"{t['collision_episodes']} | {t['errors']} | {t.get('infeasible_ref_steps', '-')} | "
            f"{t.get('repaired_steps', '-')} | {t.get('executed_infeasible_steps', '-')} | "
            f"{_num(t.get('joint_limit_excess_deg_max'), '.2f')} | {t.get('over_budget', 0)} |"
        )
    errors = [(r, e) for r in result["rows"] for e in r["errors"]]
    if errors:
        lines += ["", "## Errors", ""]
        lines += [
            f"- {r['scene']} / {r['combination']} / seed "
            f"{'-' if e['seed'] is None else e['seed']}: {e['error']}"
            for r, e in errors
        ]
    lines += [
        "",
        "goal: episodes with the expected outcome out of those run. min clearance: over "
        "obstacles and seeds. mean V_opt/V_ref: optimized mode only. A step's budget is the "
        "combination's budget, else its own step time; over budget: episodes with a walking "
        "step planned for longer than its budget.",
    ]
    return "\n".join(lines) + "\n"


def write_suite(
    out_dir: Path, records: Sequence[dict], options: dict | None = None, note: str = ""
) -> dict:
    """Write ``suite.json`` and ``suite.md`` into ``out_dir`` (each whole or not at all);
    returns the JSON content."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result = aggregate(records)
    episodes = []
    for r in records:
        e = {k: r[k] for k in ("scene", "mode", "combination", "grid", "seed", "out_dir") if k in r}
        e.setdefault("combination", r["mode"])
        if "summary" in r:
            s = r["summary"]
            worst, over = over_budget(s, _budget(r))
            e.update(
                {k: s.get(k) for k in ("reached_goal", "fell", "stop_reason", "expect")},
                ok=episode_ok(s),
                collisions=len(s.get("collisions", [])),
                plan_time_s_max=worst,
                over_budget=over,
            )
        else:
            e["error"] = r["error"]
        episodes.append(e)
    content = {"options": options or {}, **result, "episodes": episodes}
    for key, text in (
        ("json", json.dumps(content, indent=2) + "\n"),
        ("md", suite_markdown(result, note=note)),
    ):
        tmp = out_dir / f".{FILES[key]}.tmp"
        tmp.write_text(text)
        tmp.replace(out_dir / FILES[key])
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
    grid: dict | None = None,
    time_limit_s: float | None = None,
) -> tuple[list[EpisodeJob], list[dict], list[str]]:
    """The episodes to run (combination-major: every scene of the first combination, then
    the next), error records for the scenes that do not load, and the scene names in the
    order given."""
    from scenes import SceneError, list_scenes, load_scene, resolve_scene

    args = list(scene_args) or [str(p) for p in list_scenes()]
    combos = [(mode, values) for mode in modes for values in combinations(grid or {})]
    scenes, errors, names, order = [], [], {}, []
    for arg in args:
        try:
            path = resolve_scene(arg)
            scene = load_scene(path)
        except SceneError as err:
            name = Path(arg).stem or arg
            errors += [
                {
                    "scene": name,
                    "mode": mode,
                    "combination": combination_name(mode, values),
                    "grid": dict(values),
                    "seed": None,
                    "error": one_line(err),
                }
                for mode, values in combos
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
        scenes.append((scene, path))
    jobs = []
    for mode, values in combos:
        for scene, path in scenes:
            for seed in range(seeds) if seeds else [scene.seed]:
                job = EpisodeJob(
                    scene.name, str(path), mode, seed, "", deterministic, record, time_limit_s,
                    values,
                )  # fmt: skip
                folder = out_dir / scene.name / job.combination / f"seed{seed}"
                jobs.append(EpisodeJob(**{**asdict_shallow(job), "out_dir": str(folder)}))
    return jobs, errors, order


def asdict_shallow(job: EpisodeJob) -> dict:
    """The job's fields, not converted (`dataclasses.asdict` turns tuples into lists)."""
    return {name: getattr(job, name) for name in job.__dataclass_fields__}


def run_suite(
    scene_args: Sequence[str],
    out_dir: Path,
    modes: Sequence[str] = MODES,
    seeds: int | None = None,
    workers: int | None = None,
    deterministic: bool = False,
    record: bool = False,
    progress: bool = True,
    engine: str = "local",
    address: str | None = None,
    grid: dict | None = None,
    time_limit_s: float | None = None,
    resume: bool = False,
    on_start=None,
) -> dict:
    """Run the suite and write suite.json and suite.md (module docstring).

    Every finished episode is written at once into ``DIR/episodes/`` (`scripts.suite_episode`);
    with `resume`, the episodes whose file matches exactly are not run again. On Ctrl-C the
    suite.json and suite.md of the episodes finished so far are written (``"interrupted":
    true``) and the KeyboardInterrupt propagates. `on_start`: the local engine's
    ``on_start(index, job, attempt, pid)``.
    """
    from tqdm import tqdm

    if engine not in ENGINES:
        raise UsageError(f"unknown engine {engine!r}; valid engines: {', '.join(ENGINES)}")
    out_dir = Path(out_dir)
    t0 = time.perf_counter()
    jobs, errors, order = plan_jobs(
        scene_args, modes, seeds, out_dir, deterministic, record, grid, time_limit_s
    )
    commit = project_commit()
    hashes = {path: file_sha256(path) for path in {j.scene_path for j in jobs}}
    keys = [episode_key(j, hashes[j.scene_path], commit) for j in jobs]
    results: list[dict | None] = [None] * len(jobs)
    if resume:
        for i, job in enumerate(jobs):
            results[i] = finished_record(out_dir, job, keys[i])
    todo = [i for i, r in enumerate(results) if r is None]
    skipped = len(jobs) - len(todo)
    if resume:
        print(
            f"resume: skipping {skipped} finished episode(s) (exact matches), running "
            f"{len(todo)}",
            file=sys.stderr,
        )
    bar = tqdm(total=len(todo), unit="episode", desc="suite", disable=not progress)

    def done(k: int, rec: dict) -> None:
        i = todo[k]
        results[i] = rec
        write_episode(out_dir, jobs[i], keys[i], rec)
        bar.set_postfix_str(jobs[i].name)
        bar.update()

    def start(k, job, attempt, pid):
        if on_start is not None:
            on_start(todo[k], job, attempt, pid)

    interrupted = False
    try:
        pending = [jobs[i] for i in todo]
        if engine == "ray":
            run_ray(pending, done, address=address, workers=workers)
        else:
            run_local(pending, workers or 1, done, on_start=start)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
    ran = sum(results[i] is not None for i in todo)
    rank = {name: i for i, name in enumerate(dict.fromkeys(order))}
    combos = {j.combination: None for j in jobs} | {m: None for m in modes}
    crank = {c: i for i, c in enumerate(combos)}
    records = errors + [r for r in results if r is not None]
    records.sort(
        key=lambda r: (
            crank.get(r.get("combination", r["mode"]), 0),
            rank[r["scene"]],
            -1 if r["seed"] is None else r["seed"],
        )
    )
    options = {
        "scenes": list(scene_args),
        "modes": list(modes),
        "seeds": seeds,
        "engine": engine,
        "address": address,
        "workers": workers,
        "deterministic": deterministic,
        "record": record,
        "time_limit_s": time_limit_s,
        "grid": {k: list(v) for k, v in (grid or {}).items()},
        "commit": commit,
        "resume": resume,
        "skipped": skipped,
        "ran": ran,
        "interrupted": interrupted,
        "jobs": [{**asdict(j), "combination": j.combination} for j in jobs],
        "wall_time_s": round(time.perf_counter() - t0, 3),
    }
    note = (
        f"**Interrupted (Ctrl-C)**: {len(records) - len(errors)} of {len(jobs)} episodes "
        "finished; `--resume` runs the rest."
        if interrupted
        else ""
    )
    content = write_suite(out_dir, records, options, note=note)
    if interrupted:
        print(
            f"lola suite: interrupted; wrote the {len(records) - len(errors)} finished "
            f"episode(s) of {len(jobs)} into {out_dir / FILES['md']} and "
            f"{out_dir / FILES['json']} (--resume runs the rest)",
            file=sys.stderr,
        )
        raise KeyboardInterrupt
    return content


def add_suite_parser(sub) -> None:
    p = sub.add_parser("suite", help="run scenes in every mode, combination and seed, one table")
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
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help="also run every value of a lola run option (repeatable; the cross product): "
        "params=n3,n7, gradient=fd,analytic, budget=SECONDS,..., stabilizer=on,off, "
        "avoidance=on,off",
    )
    p.add_argument(
        "--time-limit",
        type=positive_float,
        metavar="SECONDS",
        help="sim-time limit of every episode [s] (default: from the distance to the goal)",
    )
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="local",
        help="local: processes on this machine (default); ray: one Ray task per episode "
        "(pip install -e '.[cluster]')",
    )
    p.add_argument(
        "--address",
        metavar="ADDR",
        help="with --engine ray: the Ray cluster's address (e.g. HEAD:6379 of 'ray start "
        "--head'; default: a local Ray instance)",
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        help="local: episodes in parallel processes (default 1: in this process); ray "
        "without --address: the local instance's CPUs (default: all)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="skip the episodes whose DIR/episodes/*.json matches exactly (options, scene "
        "file hash, commit)",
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


def check_engine_options(args: argparse.Namespace) -> None:
    """--address and --workers against --engine (UsageError, one line)."""
    if args.address and args.engine != "ray":
        raise UsageError(
            "--address goes with --engine ray (the local engine runs on this machine); "
            "add --engine ray or drop --address"
        )
    if args.address and args.workers:
        raise UsageError(
            "--workers does not go with --address: the Ray cluster's CPUs decide; drop "
            "--workers"
        )
    if args.engine == "ray":
        from scripts.suite_engines import import_ray

        import_ray()


def cmd_suite(args: argparse.Namespace) -> int:
    modes = parse_modes(args.modes)
    grid = parse_grid(args.grid, args.deterministic)
    check_engine_options(args)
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
        engine=args.engine,
        address=args.address,
        grid=grid,
        time_limit_s=args.time_limit,
        resume=args.resume,
    )
    for comb, t in content["totals"].items():
        print(
            f"{comb}: {t['goal']}/{t['episodes']} goals, {t['fell']} falls, "
            f"{t['collisions']} collisions in {t['collision_episodes']} episodes, "
            f"{t['errors']} errors, {t['over_budget']} over budget"
        )
    if args.resume:
        o = content["options"]
        print(f"resume: skipped {o['skipped']} episode(s), ran {o['ran']}")
    print(f"wrote {out / FILES['md']} and {out / FILES['json']}")
    return 0
