"""How a double support's load divides between the soles: by where the desired centre of
pressure lies between them.

The stabiliser's force-difference control (`sim.stabilizer`) asks each sole for its share
of the measured vertical force, and the servos' feed-forward (`sim.servo_feedforward`)
splits the ideal model's base wrench between the soles by the same share.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)  # also called from the stabiliser's kernel (sim/stabilizer_kernel.py)
def right_share(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """The right sole's share in [0, 1] of a double support's load: where the centre of
    pressure (px, py) projects on the segment from the left sole (ax, ay) to the right one
    (ax + bx, ay + by) (world x, y [m]); the left sole carries the rest."""
    alpha = ((px - ax) * bx + (py - ay) * by) / max(bx * bx + by * by, 1e-9)
    return min(1.0, max(0.0, alpha))


__all__ = ["right_share"]
