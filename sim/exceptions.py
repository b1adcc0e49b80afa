"""Exceptions of the simulation."""

from __future__ import annotations

from scenes.exceptions import LolaError


class SimulationError(LolaError, ValueError):
    """A request the simulation cannot honour (an unknown camera, an image larger than the
    scene's offscreen buffer); one line naming the bad value and the valid ones.

    It is also a ValueError, as these problems were before the project had its own errors.
    """
