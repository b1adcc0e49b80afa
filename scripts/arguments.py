"""Argument types of the `lola` command line: each rejects bad input with one line."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from scenes.exceptions import LolaError


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (the usage is in --help)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def run_script(
    parser: argparse.ArgumentParser,
    body: Callable[[argparse.Namespace], int],
    argv: Sequence[str] | None = None,
) -> int:
    """A script's `main`: parse `argv`, return `body(args)`; a `LolaError` (bad input) is
    one line on stderr, ``<prog>: error: ...``, and exit code 2."""
    args = parser.parse_args(argv)
    try:
        return body(args)
    except LolaError as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 2


def writable_folder(path: Path, option: str = "--out", default: str = "outputs/<scene>") -> Path:
    """`path` after checking that it can be made and written, without making it (a bad
    scene found later leaves no folder behind): the folder, or its nearest existing
    ancestor, is a folder this process may write into; else a `UsageError` naming the
    folder and the reason (one line, exit 2)."""
    from scripts.exceptions import UsageError

    base = path
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        reason = f"{base} is not a folder"
    elif not os.access(base, os.W_OK | os.X_OK):
        reason = f"no permission to write into {base}"
    else:
        return path
    raise UsageError(
        f"{option} {path}: cannot write there ({reason}); give a folder you can write to, "
        f"e.g. {default} (the default)"
    )


def _whole_number(text: str, minimum: int, expected: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"expected {expected}, got {value}")
    return value


def positive_int(text: str) -> int:
    return _whole_number(text, 1, "a positive whole number")


def non_negative_int(text: str) -> int:
    return _whole_number(text, 0, "a whole number >= 0")


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return value


def scene_or_report(arg: str):
    """The scene of a command-line argument (a file or a shipped name), or None after one
    line on stderr naming the problem (the caller exits with code 2)."""
    import sys

    from scenes import load_scene, resolve_scene
    from scenes.exceptions import LolaError

    try:
        return load_scene(resolve_scene(arg))
    except (LolaError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return None
