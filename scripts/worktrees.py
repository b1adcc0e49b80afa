"""Commits of this repository checked out beside it, to run each commit's own code.

Used by the scripts that compare two commits (`scripts/compare_summaries.py --run`, the
deterministic summaries; `scripts/bench_tick.py`, the controller tick): each commit goes into
a temporary git worktree, its episodes run there with ``python -m scripts.cli``, and the
worktrees are removed afterwards.
"""

from __future__ import annotations

import contextlib
import subprocess
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from scripts.exceptions import UsageError

ROOT = Path(__file__).resolve().parent.parent


def git(*args: str) -> str:
    """Runs git in this repository; its stdout. Raises UsageError (git's last line) on failure."""
    r = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        message = (r.stderr.strip().splitlines() or ["failed"])[-1]
        raise UsageError(f"git {' '.join(args)}: {message}")
    return r.stdout.strip()


def commit_sha(name: str) -> str:
    """The full hash of commit `name` (a hash, branch, tag or HEAD~n) in this repository."""
    r = subprocess.run(
        ["git", "rev-parse", "--verify", "--quiet", f"{name}^{{commit}}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        raise UsageError(f"'{name}' is not a commit of the repository at {ROOT}")
    return r.stdout.strip()


@contextlib.contextmanager
def checked_out(shas: Sequence[str], prefix: str) -> Iterator[list[Path]]:
    """Temporary worktrees of the commits `shas` (full hashes), removed on exit."""
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        trees = [Path(tmp) / f"tree{i}" for i in range(len(shas))]
        try:
            for tree, sha in zip(trees, shas, strict=True):
                git("worktree", "add", "--detach", "--quiet", str(tree), sha)
            yield trees
        finally:
            for tree in trees:
                if tree.exists():
                    try:
                        git("worktree", "remove", "--force", str(tree))
                    except UsageError:
                        pass  # the prune below drops its record once the folder is gone
            subprocess.run(["git", "worktree", "prune"], cwd=ROOT, capture_output=True)
