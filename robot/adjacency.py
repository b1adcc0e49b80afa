"""Which of the robot's bodies are never checked against each other for collisions.

Used by the collision monitor (MuJoCo, every tick) and by the ideal robot's self-collision
pairs, so both agree on what counts as adjacent.
"""

from __future__ import annotations

import mujoco
import numpy as np


def collision_parent(model: mujoco.MjModel, body: int, with_geoms: set[int]) -> int:
    """Nearest ancestor of `body` that carries a collision geom (0, the world, if none)."""
    b = int(model.body_parentid[body])
    while b != 0 and b not in with_geoms:
        b = int(model.body_parentid[b])
    return b


def adjacent_bodies(model: mujoco.MjModel, robot_geom_ids: np.ndarray) -> set[tuple[int, int]]:
    """Pairs of body ids (smaller first) whose geoms are never checked against each other.

    Parent-child pairs, pairs excluded in the MJCF (`model.exclude_signature`), and bodies
    joined through a chain of bodies without collision geoms of their own.
    """
    with_geoms = {int(model.geom_bodyid[g]) for g in robot_geom_ids}
    pairs: set[tuple[int, int]] = set()
    for b in range(1, model.nbody):
        parent = int(model.body_parentid[b])
        if parent != 0:
            pairs.add((min(b, parent), max(b, parent)))
        if b in with_geoms:
            cp = collision_parent(model, b, with_geoms)
            if cp != 0:
                pairs.add((min(b, cp), max(b, cp)))
    for signature in model.exclude_signature:
        b1, b2 = int(signature) >> 16, int(signature) & 0xFFFF
        pairs.add((min(b1, b2), max(b1, b2)))
    return pairs
