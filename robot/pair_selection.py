"""The broadphase's data of one pair selection of the collision model (`robot/collision_model.py`):
which pairs, the robot geoms whose poses it reads, preallocated buffers of the cull."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PairTable:
    """The collision model's pairs as arrays (n_pairs rows; geometries in the model's order).

    Attributes:
        g1, g2: Geometry indices of object 1 (robot) and object 2 (n_pairs,).
        rsum: Sum of both bounds' radii [m] (n_pairs,).
        half: Half sizes of each geometry's cull box [m] (ngeoms, 3).
        n_robot: The robot geometries come first: their number.
        ngeoms: All geometries.
        env, self_: Masks of the legs' obstacle pairs (group "env") and of the self pairs.
    """

    g1: np.ndarray
    g2: np.ndarray
    rsum: np.ndarray
    half: np.ndarray
    n_robot: int
    ngeoms: int
    env: np.ndarray
    self_: np.ndarray


class PairSelection:
    """Cull data of one pair selection: its pairs, the robot geoms whose centres it reads."""

    def __init__(self, table: PairTable, mask: np.ndarray) -> None:
        self.pairs = np.flatnonzero(mask)  # (ns,) pair indices
        self.pairs_list = self.pairs.tolist()
        used = np.zeros(table.ngeoms, dtype=bool)
        used[table.g1[mask]] = True
        used[table.g2[mask]] = True
        used[table.n_robot :] = False
        self.robot_geoms = np.flatnonzero(used)  # the robot geoms whose poses the cull reads
        self.geoms = np.stack([table.g1[mask], table.g2[mask]])  # (2, ns)
        self.close = np.empty(self.pairs.size, dtype=bool)
        self.asked = (
            bool(mask[table.env].any()),
            bool(mask[table.self_].any()),
        )
        self._rsum = table.rsum[mask]
        self._thresholds: dict[float, np.ndarray] = {}

    def threshold(self, d_cull: float) -> np.ndarray:
        """Squared centre distance below which a pair is a candidate [m^2] (-1: never)."""
        t = self._thresholds.get(d_cull)
        if t is None:
            if len(self._thresholds) > 16:
                self._thresholds.clear()
            reach = self._rsum + d_cull  # [m]; <= 0: the pair cannot be that close
            t = np.where(reach > 0.0, reach * reach, -1.0)
            self._thresholds[d_cull] = t
        return t
