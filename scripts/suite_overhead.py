"""The wall time of `lola suite` runs side by side, and each engine's per-episode overhead.

    python -m scripts.suite_overhead DIR [DIR ...]

For each suite folder (its ``suite.json`` and ``episodes/*.json``): the engine, the
workers, the episodes, the suite's wall time, the sum of the episodes' own wall times
(``summary.wall_time_s``: the episode from its start to its summary) and the overhead per
episode, ``(wall time x workers - sum of episode wall times) / episodes``: the worker time
an episode costs outside its own loop (starting the workers, imports, compiling the scene,
scheduling, sending the result back, the tail when fewer episodes than workers are left).
One Markdown row per folder; exit 2 on a folder without a suite.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from scripts.arguments import OneLineParser, run_script
from scripts.exceptions import UsageError


def suite_cost(directory: Path) -> dict:
    """The figures of one suite folder (module docstring)."""
    try:
        suite = json.loads((directory / "suite.json").read_text())
        stored = [json.loads(p.read_text()) for p in sorted(directory.glob("episodes/*.json"))]
    except (OSError, json.JSONDecodeError) as err:
        raise UsageError(f"{directory}: not a finished lola suite folder ({err})") from err
    options = suite["options"]
    walls = [
        e["record"]["summary"]["wall_time_s"] for e in stored if "summary" in e["record"]
    ]
    if not walls:
        raise UsageError(f"{directory}: no finished episode in {directory / 'episodes'}")
    workers = options.get("workers") or 1
    wall = options["wall_time_s"]
    return {
        "dir": str(directory),
        "engine": options.get("engine", "local"),
        "workers": workers,
        "episodes": len(walls),
        "wall_time_s": wall,
        "episode_wall_sum_s": sum(walls),
        "overhead_per_episode_s": (wall * workers - sum(walls)) / len(walls),
    }


def table(costs: list[dict]) -> str:
    lines = [
        "| suite | engine | workers | episodes | wall time [s] | sum of episode wall times "
        "[s] | overhead per episode [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {c['dir']} | {c['engine']} | {c['workers']} | {c['episodes']} | "
        f"{c['wall_time_s']:.1f} | {c['episode_wall_sum_s']:.1f} | "
        f"{c['overhead_per_episode_s']:.2f} |"
        for c in costs
    ]
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="suite_overhead", description="lola suite runs side by side: wall times, overhead"
    )
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="lola suite output folders")
    return parser


def _main(args: argparse.Namespace) -> int:
    print(table([suite_cost(Path(d)) for d in args.dirs]))
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_script(build_parser(), _main, argv)


if __name__ == "__main__":
    sys.exit(main())
