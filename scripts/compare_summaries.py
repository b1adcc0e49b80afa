"""Compare the deterministic summary.json of two runs, or of two commits, scene by scene.

    python scripts/compare_summaries.py DIR_A DIR_B
    python scripts/compare_summaries.py --run COMMIT_A COMMIT_B [--scenes S ...] [--keep DIR]

The first form compares ``DIR_A/<scene>/summary.json`` with ``DIR_B/<scene>/summary.json``
for every scene found under either directory. The second checks both commits out into
temporary git worktrees, runs the CI courses (the scenes that this checkout's `.ci/run`
walks, read from it; ``--scenes`` names others) with ``--check --deterministic --quiet`` in
each, each commit's own code, and compares the results: a pure refactoring leaves every
course identical. The CI courses take about 5 minutes per commit.

The wall-clock fields (`WALL_CLOCK_FIELDS`) differ from run to run and are removed before
the comparison; everything else of a deterministic run is the same on any machine. One
line per scene: ``identical``, or the first differing key paths with both values. Exit code
0 if all scenes are identical, 1 otherwise, 2 on bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if __package__ in (None, ""):  # run as `python scripts/compare_summaries.py`
    sys.path.insert(0, str(ROOT))

from scripts.arguments import OneLineParser, positive_int, run_script  # noqa: E402
from scripts.exceptions import UsageError  # noqa: E402
from scripts.worktrees import checked_out, commit_sha  # noqa: E402

#: The summary.json fields that measure wall-clock time, so differ between two runs of the
#: same deterministic episode: dotted key paths, ``[]`` standing for every item of a list.
WALL_CLOCK_FIELDS: tuple[str, ...] = (
    "wall_time_s",
    "steps[].plan_time_s",
    "steps[].predict_time_s",
    "metrics.real_time_factor",
    "metrics.tick_us_median",
    "metrics.budget_overruns",
)
#: The CI script whose `for scene in ...; do` loop lists the CI courses.
CI_RUN = ROOT / ".ci" / "run"
#: Differing key paths shown per scene (the count of the rest follows).
SHOWN_DIFFERENCES = 3
#: Longest rendering of one value in a difference line [characters].
VALUE_CHARS = 60

_MISSING = object()


def _field_parts(field: str) -> list[str]:
    """``"steps[].plan_time_s"`` -> ``["steps", "[]", "plan_time_s"]``."""
    parts = []
    for key in field.split("."):
        if key.endswith("[]"):
            parts.extend((key[:-2], "[]"))
        else:
            parts.append(key)
    return parts


def _remove(node: object, parts: list[str]) -> None:
    if not parts:
        return
    head, rest = parts[0], parts[1:]
    if head == "[]":
        if isinstance(node, list):
            for item in node:
                _remove(item, rest)
    elif isinstance(node, dict) and head in node:
        if rest:
            _remove(node[head], rest)
        else:
            del node[head]


def without_wall_clock(summary: dict, ignore: Sequence[str] = ()) -> dict:
    """A copy of a summary without the `WALL_CLOCK_FIELDS` and the `ignore` fields (same
    notation; absent ones are skipped)."""
    out = copy.deepcopy(summary)
    for field in (*WALL_CLOCK_FIELDS, *ignore):
        _remove(out, _field_parts(field))
    return out


def _same(a: object, b: object) -> bool:
    """Leaf equality: same JSON type and value (NaN equals NaN, 1 differs from 1.0)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def differences(a: object, b: object, path: str = "") -> Iterator[tuple[str, object, object]]:
    """(key path, value in a, value in b) of every difference, in document order.

    A key present on one side only gives the other side `_MISSING`; lists of different
    lengths give their lengths at the list's path, then the differences of the common items.
    """
    if isinstance(a, dict) and isinstance(b, dict):
        for key in [*a, *(k for k in b if k not in a)]:
            sub = f"{path}.{key}" if path else str(key)
            va, vb = a.get(key, _MISSING), b.get(key, _MISSING)
            if va is _MISSING or vb is _MISSING:
                yield sub, va, vb
            else:
                yield from differences(va, vb, sub)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield f"{path} (length)", len(a), len(b)
        for i, (va, vb) in enumerate(zip(a, b, strict=False)):
            yield from differences(va, vb, f"{path}[{i}]")
    elif not _same(a, b):
        yield path or "(top level)", a, b


def _show(value: object) -> str:
    if value is _MISSING:
        return "<missing>"
    text = json.dumps(value)
    return text if len(text) <= VALUE_CHARS else text[: VALUE_CHARS - 3] + "..."


def _load(path: Path) -> dict:
    try:
        summary = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise UsageError(f"cannot read {path}: {' '.join(str(err).split())}") from err
    if not isinstance(summary, dict):
        raise UsageError(f"{path}: expected a JSON object, got {type(summary).__name__}")
    return summary


def _scene_dirs(directory: Path) -> set[str]:
    if not directory.is_dir():
        raise UsageError(f"'{directory}' is not a directory")
    return {p.parent.name for p in directory.glob("*/summary.json")}


def compare_scene(
    scene: str, dir_a: Path, dir_b: Path, ignore: Sequence[str] = ()
) -> tuple[bool, str]:
    """(identical?, the scene's line) for ``<dir>/<scene>/summary.json`` of both sides,
    without the wall-clock fields and `ignore`."""
    path_a, path_b = dir_a / scene / "summary.json", dir_b / scene / "summary.json"
    missing = [str(d) for d, p in ((dir_a, path_a), (dir_b, path_b)) if not p.is_file()]
    if missing:
        return False, f"{scene}: no summary.json in {' and '.join(missing)}"
    a, b = (without_wall_clock(_load(p), ignore) for p in (path_a, path_b))
    found = list(differences(a, b))
    if not found:
        return True, f"{scene}: identical"
    shown = "; ".join(f"{p}: {_show(va)} != {_show(vb)}" for p, va, vb in found[:SHOWN_DIFFERENCES])
    rest = len(found) - SHOWN_DIFFERENCES
    more = f" (and {rest} more)" if rest > 0 else ""
    count = f"{len(found)} difference{'s' if len(found) > 1 else ''}"
    return False, f"{scene}: {count}: {shown}{more}"


def compare_directories(
    dir_a: Path, dir_b: Path, scenes: Sequence[str] | None = None, ignore: Sequence[str] = ()
) -> tuple[bool, list[str]]:
    """(all identical?, one line per scene) for the scenes given, or all found under either;
    `ignore`: fields left out besides the wall-clock ones.

    Raises:
        UsageError: a directory does not exist, neither holds a summary, or a summary is
            not a JSON object.
    """
    found_a, found_b = _scene_dirs(dir_a), _scene_dirs(dir_b)
    if scenes is None:
        scenes = sorted(found_a | found_b)
        if not scenes:
            raise UsageError(f"no <scene>/summary.json under '{dir_a}' or '{dir_b}'")
    results = [compare_scene(scene, dir_a, dir_b, ignore) for scene in scenes]
    return all(ok for ok, _ in results), [line for _, line in results]


def ci_courses(ci_run: Path = CI_RUN) -> tuple[str, ...]:
    """The scenes the CI script's ``for scene in ...; do`` loop runs."""
    try:
        text = ci_run.read_text()
    except OSError as err:
        raise UsageError(f"cannot read the CI courses from {ci_run}: {err.strerror}") from err
    match = re.search(r"for scene in ([^;]*);", text.replace("\\\n", " "))
    if not match or not match.group(1).split():
        raise UsageError(f"no 'for scene in ...; do' loop in {ci_run}")
    return tuple(match.group(1).split())


def _run_scene(worktree: Path, label: str, scene: str, out: Path) -> None:
    """One CI episode of the commit checked out in `worktree`; its log in ``<out>.log``."""
    start = time.monotonic()
    command = [sys.executable, "-m", "scripts.cli", "run", scene]
    command += ["--check", "--deterministic", "--quiet", "--out", str(out)]
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    with open(f"{out}.log", "w") as log:
        r = subprocess.run(command, cwd=worktree, env=env, stdout=log, stderr=subprocess.STDOUT)
    note = "" if r.returncode == 0 else f", exit code {r.returncode} (log: {out}.log)"
    print(f"  {label} {scene}: {time.monotonic() - start:.0f} s{note}", file=sys.stderr)


def run_commits(
    commit_a: str, commit_b: str, scenes: Sequence[str], out: Path, jobs: int = 1
) -> tuple[Path, Path]:
    """Run `scenes` deterministically at both commits; their outputs in ``out/a``, ``out/b``.

    Each commit is checked out into a temporary git worktree (removed afterwards) and its
    own code runs there, so the commits need not contain this script.
    """
    shas = [commit_sha(commit_a), commit_sha(commit_b)]
    dirs = (out / "a", out / "b")
    with checked_out(shas, prefix="compare_summaries_") as trees:
        tasks = [
            (tree, f"{label} {sha[:8]}", scene, directory / scene)
            for tree, label, sha, directory in zip(trees, "ab", shas, dirs, strict=True)
            for scene in scenes
        ]
        for directory in dirs:
            directory.mkdir(parents=True, exist_ok=True)
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            list(pool.map(lambda task: _run_scene(*task), tasks))
    return dirs


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="compare_summaries",
        description="Compare deterministic summary.json files scene by scene, without the "
        "wall-clock fields " + ", ".join(WALL_CLOCK_FIELDS) + ".",
    )
    parser.add_argument(
        "a", metavar="A", help="a directory of <scene>/summary.json (a commit with --run)"
    )
    parser.add_argument("b", metavar="B", help="the directory (commit) to compare it with")
    parser.add_argument(
        "--run",
        action="store_true",
        help="A and B are commits: run the CI courses of .ci/run at each and compare",
    )
    parser.add_argument(
        "--scenes",
        nargs="+",
        metavar="SCENE",
        help="these scenes only (with --run: these, not the CI courses)",
    )
    parser.add_argument(
        "--keep", metavar="DIR", help="with --run: keep outputs and logs in DIR/a, DIR/b"
    )
    parser.add_argument(
        "--jobs", type=positive_int, default=1, help="with --run: episodes at once (default 1)"
    )
    parser.add_argument(
        "--ignore",
        nargs="+",
        default=[],
        metavar="FIELD",
        help="also leave out these fields (dotted paths, [] for every list item, e.g. "
        "steps[].standing: a key that B adds)",
    )
    return parser


def _main(args: argparse.Namespace) -> int:
    if not args.run:
        if args.keep or args.jobs != 1:
            raise UsageError("--keep and --jobs go with --run")
        ok, lines = compare_directories(Path(args.a), Path(args.b), args.scenes, args.ignore)
    else:
        scenes = tuple(args.scenes) if args.scenes else ci_courses()
        with tempfile.TemporaryDirectory(prefix="compare_summaries_out_") as tmp:
            out = Path(args.keep) if args.keep else Path(tmp)
            dir_a, dir_b = run_commits(args.a, args.b, scenes, out, args.jobs)
            ok, lines = compare_directories(dir_a, dir_b, scenes, args.ignore)
    print("\n".join(lines))
    return 0 if ok else 1


def main(argv: list[str] | None = None) -> int:
    return run_script(build_parser(), _main, argv)


if __name__ == "__main__":
    sys.exit(main())
