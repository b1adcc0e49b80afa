"""`lola validate SCENE...`: the checks `lola run` makes before its first tick, without running.

Each SCENE is a file or the name of a shipped scene, as `lola run` takes it. The checks are
the functions `lola run` calls: `scenes.resolve_scene` and `scenes.load_scene` (the file,
UTF-8 TOML, every key and value, mesh files, obstacles clear of the start stance), then
`sim.episode_setup.check_scene` (MuJoCo compiles the scene with its model error; explicit
footsteps alternate and start with the foot the first step swings). Nothing is planned,
simulated or written.

One line per scene on stdout, in the order given: ``ok  NAME (PATH)``, or ``bad PATH:
problem`` (PATH as given when it is neither a file nor a scene name). Exit code 0 if every
scene is ok, 2 if any is bad.

What it leaves to the episode is an outcome, not bad input: whether the planner finds a way
to the goal (a walled-in goal, a goal inside an obstacle: `stop_reason` "unreachable"),
falls, collisions.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from scenes.exceptions import LolaError


def validate_scene(arg: str) -> tuple[bool, str]:
    """Check one command-line scene argument; returns (ok, the line to print)."""
    from scenes import load_scene, resolve_scene
    from sim.episode_setup import check_scene

    path: Path | None = None
    try:
        path = resolve_scene(arg)
        scene = load_scene(path)
        check_scene(scene)
    except LolaError as err:
        where = arg if path is None else str(path)
        return False, f"bad {where}: {_problem(err, path)}"
    return True, f"ok  {scene.name} ({path})"


def _problem(err: LolaError, path: Path | None) -> str:
    """The error's message (one line, as `lola run` prints it), without the file's name
    that the line starts with."""
    text = str(err)
    if path is not None:
        for prefix in {str(path), str(path.resolve())}:
            if text.startswith(prefix + ": "):
                return text[len(prefix) + 2 :]
    return text


def cmd_validate(args: argparse.Namespace) -> int:
    all_ok = True
    for arg in args.scenes:
        ok, line = validate_scene(arg)
        print(line, flush=True)
        all_ok &= ok
    return 0 if all_ok else 2


def add_validate_parser(sub) -> None:
    """Add `lola validate` to the `lola` sub-command parsers."""
    p = sub.add_parser(
        "validate",
        help="check scenes as `lola run` does before its first tick, without running",
    )
    p.add_argument(
        "scenes",
        nargs="+",
        metavar="SCENE",
        help="scene files, or scene names from scenes/",
    )
    p.set_defaults(func=cmd_validate)
