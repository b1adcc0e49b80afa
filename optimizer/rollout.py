"""Kinematic rollout of a walking pattern: eq. (13) integrated with forward Euler.

    q_{i+1} = q_i (+) dt_i * f(q_i, w_d(t_i), wd_d(t_i))                           (14)

`f` is the very control law the controller runs (`ControlLaw.velocity`); only the time
step differs (the controller: 1.5 ms; the prediction: 6 x that, 9 ms). The grid covers
[t_start, t_end) of the step in equal steps and a shorter last one, so that the rollout
ends exactly at the step's end whatever the step time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.walking_pattern import StepPattern, TaskSamples
from robot.control_law import ControlLaw, TaskReference, rot_z


def fill_reference(samples: TaskSamples, i: int, ref: TaskReference) -> TaskReference:
    """Copy sample `i` of a walking pattern into a TaskReference (in place)."""
    ref.com_pos_m[:] = samples.com_pos_m[i]
    ref.com_vel_mps[:] = samples.com_vel_mps[i]
    ref.torso_rot[:] = rot_z(samples.torso_yaw_rad[i])
    ref.torso_omega_radps[:] = (0.0, 0.0, samples.torso_yaw_rate_radps[i])
    ref.foot_pos_m[:] = samples.foot_pos_m[i]
    ref.foot_vel_mps[:] = samples.foot_vel_mps[i]
    for k in range(2):
        ref.foot_rot[k] = rot_z(samples.foot_yaw_rad[i, k])
        ref.foot_omega_radps[k] = (0.0, 0.0, samples.foot_yaw_rate_radps[i, k])
    ref.swing = int(samples.swing_foot[i])
    ref.swing_phase = float(samples.swing_phase[i])
    ref.swing_duration_s = float(samples.swing_duration_s[i])
    return ref


def time_grid(t_start_s: float, t_end_s: float, dt_s: float) -> np.ndarray:
    """Integration times t_0 = t_start < ... < t_n = t_end, equal steps but the last."""
    n = int(np.floor((t_end_s - t_start_s) / dt_s + 1e-9))
    t = t_start_s + dt_s * np.arange(n + 1)
    if t_end_s - t[-1] > 1e-9:
        t = np.append(t, t_end_s)
    return t


@dataclass
class Rollout:
    """States of a kinematic rollout on the grid `t_s` (n + 1 samples)."""

    t_s: np.ndarray  # (n + 1,)
    q: np.ndarray  # (n + 1, nq) pinocchio configurations
    v: np.ndarray  # (n, nv) the law's velocity on each interval
    task_error: np.ndarray  # (n, 18) w_d - w(q) at each evaluation


def rollout(
    law: ControlLaw,
    q0: np.ndarray,
    pattern: StepPattern,
    dt_s: float,
    t_end_s: float | None = None,
) -> Rollout:
    """Integrate the control law over the step of `pattern` from the configuration q0."""
    t = time_grid(pattern.t_start_s, pattern.t_end_s if t_end_s is None else t_end_s, dt_s)
    samples = pattern.sample(t[:-1])
    n = t.size - 1
    q = np.empty((n + 1, law.model.nq))
    v = np.empty((n, law.model.nv))
    err = np.empty((n, 18))
    q[0] = q0
    ref = TaskReference()
    for i in range(n):
        fill_reference(samples, i, ref)
        q[i + 1] = law.step(q[i], ref, t[i + 1] - t[i])
        v[i] = law.v
        err[i] = law.error
    return Rollout(t, q, v, err)
