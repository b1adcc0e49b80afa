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

The table (its rows, totals and files): `scripts.suite_table`.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

from scripts.arguments import positive_float, positive_int, writable_folder
from scripts.exceptions import UsageError
from scripts.suite_engines import ENGINES, run_local, run_ray
from scripts.suite_episode import (
    MODES,
    EpisodeJob,
    episode_key,
    finished_record,
    one_line,
    optimizer_config,
    project_commit,
    run_job,
    scene_hashes,
    write_episode,
)
from scripts.suite_grid import combination_name, combinations, parse_grid
from scripts.suite_table import (
    FILES,
    aggregate,
    aggregate_row,
    episode_ok,
    over_budget,
    suite_markdown,
    write_suite,
)

__all__ = [
    "MODES",
    "EpisodeJob",
    "FILES",
    "aggregate",
    "aggregate_row",
    "episode_ok",
    "over_budget",
    "optimizer_config",
    "one_line",
    "run_job",
    "run_jobs",
    "run_suite",
    "suite_markdown",
    "write_suite",
]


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
    combos = [(mode, values) for mode in modes for values in combinations(grid or {}, mode)]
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
        scenes.append((scene, path.resolve()))  # absolute: a worker's folder may differ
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


def run_jobs(jobs: Sequence[EpisodeJob], workers: int, progress: bool = True) -> list[dict]:
    """The records of `jobs` in job order, run by the local engine in `workers` processes
    (no episode files: for scripts that make their own jobs, e.g. step_over_sweep.py)."""
    from tqdm import tqdm

    records: list[dict] = [{}] * len(jobs)
    with tqdm(total=len(jobs), unit="episode", desc="suite", disable=not progress) as bar:

        def done(i: int, record: dict) -> None:
            records[i] = record
            bar.update()

        run_local(jobs, workers, done)
    return records


def _resumed(out_dir: Path, jobs: Sequence[EpisodeJob], keys: list[dict]) -> list[dict | None]:
    """The stored record of each job whose episode file matches its key exactly, else None;
    prints how many are skipped and how many will run."""
    results = [finished_record(out_dir, job, key) for job, key in zip(jobs, keys, strict=True)]
    skipped = sum(r is not None for r in results)
    print(
        f"resume: skipping {skipped} finished episode(s) (exact matches), running "
        f"{len(jobs) - skipped}",
        file=sys.stderr,
    )
    return results


def _in_order(records: list[dict], jobs: Sequence[EpisodeJob], modes, order) -> list[dict]:
    """The records combination-major, then in the scenes' order, then by seed."""
    scene_rank = {name: i for i, name in enumerate(dict.fromkeys(order))}
    combos = {j.combination: None for j in jobs} | {m: None for m in modes}
    comb_rank = {c: i for i, c in enumerate(combos)}
    return sorted(
        records,
        key=lambda r: (
            comb_rank.get(r.get("combination", r["mode"]), 0),
            scene_rank[r["scene"]],
            -1 if r["seed"] is None else r["seed"],
        ),
    )


def _run_engine(jobs, done, engine, address, workers, on_start, info: dict) -> bool:
    """Run `jobs` on the engine; True if Ctrl-C ended it. `info`: `run_ray`'s."""
    try:
        if engine == "ray":
            run_ray(jobs, done, address=address, workers=workers, info=info)
        else:
            run_local(jobs, workers or 1, done, on_start=on_start)
    except KeyboardInterrupt:
        return True
    return False


def _write(out_dir: Path, records: list[dict], options: dict, finished: int, total: int):
    """Write suite.json and suite.md; after Ctrl-C (``options["interrupted"]``) those of the
    episodes finished so far, with a note, and raise KeyboardInterrupt again."""
    interrupted = options["interrupted"]
    note = (
        f"**Interrupted (Ctrl-C)**: {finished} of {total} episodes finished; "
        "`--resume` runs the rest."
        if interrupted
        else ""
    )
    content = write_suite(out_dir, records, options, note=note)
    if interrupted:
        print(
            f"lola suite: interrupted; wrote the {finished} finished episode(s) of {total} "
            f"into {out_dir / FILES['md']} and {out_dir / FILES['json']} (--resume runs "
            "the rest)",
            file=sys.stderr,
        )
        raise KeyboardInterrupt
    return content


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
    out_dir = Path(out_dir).resolve()  # absolute: a worker's folder may differ
    t0 = time.perf_counter()
    jobs, errors, order = plan_jobs(
        scene_args, modes, seeds, out_dir, deterministic, record, grid, time_limit_s
    )
    commit = project_commit(exclude=out_dir)
    hashes = {path: scene_hashes(path) for path in {j.scene_path for j in jobs}}
    keys = [episode_key(j, hashes[j.scene_path], commit) for j in jobs]
    results = _resumed(out_dir, jobs, keys) if resume else [None] * len(jobs)
    todo = [i for i, r in enumerate(results) if r is None]
    bar = tqdm(total=len(todo), unit="episode", desc="suite", disable=not progress)

    def done(k: int, rec: dict) -> None:
        results[todo[k]] = rec
        write_episode(out_dir, jobs[todo[k]], keys[todo[k]], rec)
        bar.set_postfix_str(jobs[todo[k]].name)
        bar.update()

    def start(k, job, attempt, pid):
        if on_start is not None:
            on_start(todo[k], job, attempt, pid)

    with bar:
        info: dict = {}
        todo_jobs = [jobs[i] for i in todo]
        interrupted = _run_engine(todo_jobs, done, engine, address, workers, start, info)
    records = _in_order(errors + [r for r in results if r is not None], jobs, modes, order)
    finished = len(records) - len(errors)
    options = {
        "scenes": list(scene_args),
        "modes": list(modes),
        "seeds": seeds,
        "engine": engine,
        "address": address,
        # the most episodes at once: --workers, else (Ray) the CPUs of the instance joined
        "workers": (workers or 1) if engine == "local" else (workers or info.get("cpus")),
        "deterministic": deterministic,
        "record": record,
        "time_limit_s": time_limit_s,
        "grid": {k: list(v) for k, v in (grid or {}).items()},
        "commit": commit,
        "resume": resume,
        "skipped": len(jobs) - len(todo),
        "ran": sum(results[i] is not None for i in todo),
        "interrupted": interrupted,
        "jobs": [{**asdict(j), "combination": j.combination} for j in jobs],
        "wall_time_s": round(time.perf_counter() - t0, 3),
    }
    return _write(out_dir, records, options, finished, len(jobs))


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
            "--workers does not go with --address: the Ray cluster's CPUs decide; drop --workers"
        )
    if args.engine == "ray":
        from scripts.suite_engines import import_ray

        import_ray()


def cmd_suite(args: argparse.Namespace) -> int:
    modes = parse_modes(args.modes)
    grid = parse_grid(args.grid, args.deterministic)
    check_engine_options(args)
    out = writable_folder(Path(args.out), default="outputs/suite")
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
