"""Exceptions of the scenes package."""

from __future__ import annotations


class SceneError(ValueError):
    """A scene file or scene dict is invalid.

    The message is one line, ``"<source>: <key path>: <problem>"``, e.g.
    ``"scenes/bar.toml: obstacles[2].size: must be > 0 m, got -0.1"``. The parts are kept as
    attributes so tools can point at the bad key without parsing the message.

    Attributes:
        problem: What is wrong, and the valid alternatives where there are some.
        source: The file (or other origin) the scene came from, or None.
        key: Key path inside the scene, like ``"obstacles[2].size"``, or None for the
            whole file.
    """

    def __init__(self, problem: str, source: str | None = None, key: str | None = None):
        # Collapse whitespace so that embedded reprs or parser messages keep it to one line.
        problem = " ".join(str(problem).split())
        super().__init__(problem, source, key)
        self.problem = problem
        self.source = source
        self.key = key

    def __str__(self) -> str:
        return ": ".join(part for part in (self.source, self.key, self.problem) if part)
