"""Step-time adaption (Hildebrandt et al. 2016, Sec. III-D, eq. (9)).

The step time follows the desired walking speed, T_step = delta_l / |v_des|, clipped to the
range [T_step,min, T_step,max] that the robot's dynamics allow.
"""

from __future__ import annotations

import math

import numpy as np

from planner.exceptions import PlanningError


def step_time_s(delta_l_m: float, v_des_mps: float, t_min_s: float, t_max_s: float) -> float:
    """Step duration of eq. (9): clip(delta_l / |v_des|, t_min, t_max) in [s].

    Args:
        delta_l_m: Displacement of the next foothold along the walking direction in [m],
            >= 0 (see :func:`step_length_along`).
        v_des_mps: Desired walking speed in [m/s], non-zero; its sign is ignored.
        t_min_s: Shortest step time T_step,min in [s], > 0.
        t_max_s: Longest step time T_step,max in [s], >= t_min_s (may be inf).

    Raises:
        PlanningError: NaN input, v_des_mps == 0, delta_l_m < 0, t_min_s <= 0 or
            t_min_s > t_max_s.
    """
    inputs = {
        "delta_l_m": delta_l_m,
        "v_des_mps": v_des_mps,
        "t_min_s": t_min_s,
        "t_max_s": t_max_s,
    }
    for name, value in inputs.items():
        if math.isnan(float(value)):
            raise PlanningError(f"{name} must not be NaN (inputs: {inputs})")
    if v_des_mps == 0.0:
        raise PlanningError(
            "v_des_mps must be non-zero: eq. (9) divides the step length by |v_des|; "
            f"got {v_des_mps!r}"
        )
    if delta_l_m < 0.0:
        raise PlanningError(f"delta_l_m is a distance and must be >= 0 m, got {delta_l_m!r}")
    if t_min_s <= 0.0 or math.isinf(t_min_s):
        raise PlanningError(f"t_min_s must be finite and > 0 s, got {t_min_s!r}")
    if t_min_s > t_max_s:
        raise PlanningError(
            f"t_min_s must be <= t_max_s, got t_min_s={t_min_s!r} > t_max_s={t_max_s!r}"
        )
    nominal_s = float(delta_l_m) / abs(float(v_des_mps))
    return float(min(max(nominal_s, float(t_min_s)), float(t_max_s)))


def step_length_along(stance_xy_m, next_xy_m, walking_dir_yaw_rad: float) -> float:
    """Step length delta_l [m] for eq. (9): horizontal displacement from the current stance
    foothold to the next foothold projected on the walking direction, as an absolute value
    (a backward step along the walking direction gives a positive length).

    Args:
        stance_xy_m: Current stance foothold (x, y) in the world frame [m].
        next_xy_m: Next foothold (x, y) in the world frame [m].
        walking_dir_yaw_rad: Walking direction as a yaw angle about the world z axis [rad].
    """
    stance = np.asarray(stance_xy_m, dtype=float)
    nxt = np.asarray(next_xy_m, dtype=float)
    if stance.shape != (2,) or nxt.shape != (2,):
        raise PlanningError(
            f"footholds must be (x, y) pairs, got shapes {stance.shape} and {nxt.shape}"
        )
    if not (np.all(np.isfinite(stance)) and np.all(np.isfinite(nxt))):
        raise PlanningError(f"footholds must be finite, got {stance.tolist()} and {nxt.tolist()}")
    if not math.isfinite(walking_dir_yaw_rad):
        raise PlanningError(f"walking_dir_yaw_rad must be finite, got {walking_dir_yaw_rad!r}")
    direction = np.array([math.cos(walking_dir_yaw_rad), math.sin(walking_dir_yaw_rad)])
    return float(abs((nxt - stance) @ direction))
