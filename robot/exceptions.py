"""Exceptions of the ideal robot (control law, collision model)."""

from __future__ import annotations

from scenes.exceptions import LolaError


class RobotError(LolaError, ValueError):
    """A robot setting (control gains, collision settings) or a request to the robot's models
    is invalid. One line naming the bad value and the valid alternatives. A ValueError too,
    so that callers that caught the bare error keep working."""
