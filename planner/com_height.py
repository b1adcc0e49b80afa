"""CoM height as piecewise quintic polynomials (Hildebrandt et al. 2016, Sec. III-C, p_CoM).

Within step k (time [t_k, t_{k+1}]) the CoM height moves from its value at the step's start
to its target at the step's end by the minimum-jerk quintic blend

    z(t) = z_start,k + (z_end,k - z_start,k) b(s),   s = (t - t_k) / (t_{k+1} - t_k),
    b(s) = 10 s^3 - 15 s^4 + 6 s^5,

which has zero velocity and acceleration at both ends, so z, zd and zdd are continuous over
step boundaries. The step's end target is z_end,k = z_sole,k + H_k with the optimisation
parameter H_k [m] = CoM height above the stance sole at the end of step k, and z_sole,k the
stance sole height [m] (zero by default, then H_k is simply the world CoM height). The start
value of step 0 is the given initial height; step k > 0 starts at z_end,k-1.

z is affine in the H_k, so dz/dH (and the time derivatives) are exact and independent of H.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from planner.exceptions import PlanningError


class QuinticBlend(NamedTuple):
    """Minimum-jerk blend b(s) and its derivatives d b/ds, d2 b/ds2 (dimensionless)."""

    value: np.ndarray
    rate: np.ndarray
    curvature: np.ndarray


def quintic_blend(s) -> QuinticBlend:
    """b(s) = 10 s^3 - 15 s^4 + 6 s^5 with derivatives, for s clipped to [0, 1]."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    s2 = s * s
    return QuinticBlend(
        s2 * s * (10.0 + s * (-15.0 + 6.0 * s)),
        30.0 * s2 * (1.0 - s) ** 2,
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
    )


class CoMHeightState(NamedTuple):
    """CoM height z_m (n,) [m], velocity zd_mps (n,) [m/s], acceleration zdd_mps2 (n,) [m/s^2]."""

    z_m: np.ndarray
    zd_mps: np.ndarray
    zdd_mps2: np.ndarray


class CoMHeightJacobian(NamedTuple):
    """dz/dH (n, K) [-], dzd/dH (n, K) [1/s], dzdd/dH (n, K) [1/s^2] for the K step heights."""

    dz_dheights: np.ndarray
    dzd_dheights: np.ndarray
    dzdd_dheights: np.ndarray


@dataclass(frozen=True)
class CoMHeightProfile:
    """Piecewise-quintic CoM height over K steps.

    Attributes:
        step_times_s: Step boundaries t_0 < t_1 < ... < t_K in [s], (K + 1,).
        start_height_m: CoM height z_0 at t_0 in [m] (world frame).
        end_heights_m: H_1..H_K, CoM height above the stance sole at the end of each step
            in [m], (K,).
        stance_sole_heights_m: Stance sole height of each step in [m], (K,); defaults to
            zeros, i.e. the H_k are world heights.

    Times outside [t_0, t_K] are clipped (the height is held constant outside).
    """

    step_times_s: np.ndarray
    start_height_m: float
    end_heights_m: np.ndarray
    stance_sole_heights_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        times = np.atleast_1d(np.asarray(self.step_times_s, dtype=float)).copy()
        heights = np.atleast_1d(np.asarray(self.end_heights_m, dtype=float)).copy()
        if times.ndim != 1 or times.size < 2 or not np.all(np.isfinite(times)):
            raise PlanningError(
                f"step_times_s must be a finite 1-D array of >= 2 times, got {self.step_times_s!r}"
            )
        if np.any(np.diff(times) <= 0.0):
            raise PlanningError(f"step_times_s must increase strictly, got {times.tolist()}")
        n_steps = times.size - 1
        if heights.shape != (n_steps,) or not np.all(np.isfinite(heights)):
            raise PlanningError(
                f"end_heights_m must be {n_steps} finite heights (one per step), got "
                f"{self.end_heights_m!r}"
            )
        if self.stance_sole_heights_m is None:
            soles = np.zeros(n_steps)
        else:
            soles = np.atleast_1d(np.asarray(self.stance_sole_heights_m, dtype=float)).copy()
            if soles.shape != (n_steps,) or not np.all(np.isfinite(soles)):
                raise PlanningError(
                    f"stance_sole_heights_m must be {n_steps} finite heights, got "
                    f"{self.stance_sole_heights_m!r}"
                )
        start = float(self.start_height_m)
        if not np.isfinite(start):
            raise PlanningError(f"start_height_m must be finite, got {self.start_height_m!r}")
        for array in (times, heights, soles):
            array.setflags(write=False)
        object.__setattr__(self, "step_times_s", times)
        object.__setattr__(self, "end_heights_m", heights)
        object.__setattr__(self, "stance_sole_heights_m", soles)
        object.__setattr__(self, "start_height_m", start)

    @property
    def n_steps(self) -> int:
        """Number K of steps."""
        return self.end_heights_m.size

    @property
    def knot_heights_m(self) -> np.ndarray:
        """World CoM heights at the step boundaries [z_0, z_end,1..z_end,K] in [m], (K + 1,)."""
        return np.concatenate(
            [[self.start_height_m], self.stance_sole_heights_m + self.end_heights_m]
        )

    def _locate(self, t_s) -> tuple[np.ndarray, QuinticBlend, np.ndarray]:
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        if t_s.ndim != 1 or not np.all(np.isfinite(t_s)):
            raise PlanningError(f"t_s must be a finite 1-D array, got shape {t_s.shape}")
        times = self.step_times_s
        t_clipped = np.clip(t_s, times[0], times[-1])
        step = np.clip(np.searchsorted(times, t_clipped, side="right") - 1, 0, self.n_steps - 1)
        duration = times[step + 1] - times[step]
        blend = quintic_blend((t_clipped - times[step]) / duration)
        return step, blend, duration

    def evaluate(self, t_s) -> CoMHeightState:
        """CoM height, vertical velocity and acceleration at times ``t_s`` [s], (n,) each."""
        step, blend, duration = self._locate(t_s)
        knots = self.knot_heights_m
        rise = knots[step + 1] - knots[step]
        return CoMHeightState(
            knots[step] + rise * blend.value,
            rise * blend.rate / duration,
            rise * blend.curvature / duration**2,
        )

    def height_jacobian(self, t_s) -> CoMHeightJacobian:
        """Exact derivatives of z, zd, zdd at ``t_s`` [s] w.r.t. end_heights_m, (n, K) each.

        In step k, z depends on H_k through b(s) and on H_{k-1} (its start) through 1 - b(s).
        """
        step, blend, duration = self._locate(t_s)
        n = step.size
        rows = np.arange(n)
        prev = step > 0
        # Weights of the step's end height and of its start height (= previous end height).
        end_weights = (blend.value, blend.rate / duration, blend.curvature / duration**2)
        start_weights = (1.0 - end_weights[0], -end_weights[1], -end_weights[2])
        jac = []
        for end_w, start_w in zip(end_weights, start_weights, strict=True):
            out = np.zeros((n, self.n_steps))
            out[rows, step] = end_w
            out[rows[prev], step[prev] - 1] = start_w[prev]
            jac.append(out)
        return CoMHeightJacobian(*jac)
