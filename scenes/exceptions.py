"""The project's exception hierarchy starts here, in its lowest layer.

`LolaError` is the base of every error the project raises for bad input or for a scene,
planning or usage problem; the command line catches only it (one line, exit code 2). Each
package adds its own under it: `SceneError` here, `planner.exceptions.PlanningError`,
`optimizer.exceptions.OptimizerError`, `sim.exceptions.SimulationError`,
`scripts.exceptions.UsageError`. Programmer errors (a wrong shape or type passed between the
project's own modules) stay ValueError/TypeError.
"""

from __future__ import annotations


class LolaError(Exception):
    """Base of the project's errors: bad input, scene, planning or usage problems."""


class SceneError(LolaError, ValueError):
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
