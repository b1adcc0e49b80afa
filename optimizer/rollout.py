"""Kinematic rollout of a walking pattern: eq. (13) integrated with forward Euler, the one
place where eqs. (13)-(14) run over a step (the prediction and its sensitivities observe it).

    q_{i+1} = q_i (+) dt_i * f(q_i, w_d(t_i), wd_d(t_i))                           (14)

`f` is the very control law the controller runs (`ControlLaw.velocity`); only the time
step differs (the controller: 1.5 ms; the prediction: 6 x that, 9 ms). The grid covers
[t_start, t_end) of the step in equal steps and a shorter last one, so that the rollout
ends exactly at the step's end whatever the step time.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Protocol

import numpy as np

from planner.walking_pattern import StepPattern, TaskSamples
from robot.control_law import REFERENCE_SIZE, REFERENCE_VIEWS, ControlLaw, TaskReference


def _rotations(R: np.ndarray, yaw: np.ndarray, pitch: np.ndarray | None = None) -> None:
    """R (n, 3, 3) = Rz(yaw) Ry(pitch) of n samples, written in place: the entries of
    `rot_z(yaw) @ rot_y(pitch)` (whose other products are exact zeros), to the bit, signed
    zeros included, without building either matrix."""
    c, s = np.cos(yaw), np.sin(yaw)
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = c, -s, 0.0
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = s, c, 0.0
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = 0.0, 0.0, 1.0
    if pitch is None:
        return
    k = np.flatnonzero(pitch != 0.0)
    c, s, p = c[k], s[k], pitch[k]
    cp, sp = np.cos(p), np.sin(p)
    # "+ 0.0": where s (or a denormal pitch's c sp) is 0 the product's sum of zeros is +0
    R[k, 0, 0], R[k, 0, 1], R[k, 0, 2] = c * cp, -s + 0.0, c * sp + 0.0
    R[k, 1, 0], R[k, 1, 1], R[k, 1, 2] = s * cp + 0.0, c, s * sp + 0.0
    R[k, 2, 0], R[k, 2, 1], R[k, 2, 2] = -sp, 0.0, cp


class ReferenceTable:
    """Every sample of a walking pattern in the flat layout of `TaskReference` (pos (n, 9),
    rot (n, 3, 3, 3), vel (n, 18), the toes, the CoP, the swing's foot, phase and duration),
    built with a few array operations; :meth:`fill` copies sample i into a reference.

    The rollout and the controller's step read their references from one (a sample's
    rotations and angular rates, computed one sample at a time, were a tenth of a
    prediction sample)."""

    def __init__(self, samples: TaskSamples) -> None:
        n = samples.com_pos_m.shape[0]
        self.pos = np.empty((n, 9))
        self.pos[:, 0:3] = samples.com_pos_m
        self.pos[:, 3:9] = samples.foot_pos_m.reshape(n, 6)
        self.rot = np.empty((n, 3, 3, 3))
        _rotations(self.rot[:, 0], samples.torso_yaw_rad)
        for k in range(2):
            _rotations(self.rot[:, 1 + k], samples.foot_yaw_rad[:, k], samples.foot_pitch_rad[:, k])
        self.vel = np.zeros((n, 18))
        self.vel[:, 0:3] = samples.com_vel_mps
        self.vel[:, 5] = samples.torso_yaw_rate_radps
        feet = self.vel[:, 6:18].reshape(n, 2, 6)
        feet[:, :, 0:3] = samples.foot_vel_mps
        yaw, rate = samples.foot_yaw_rad, samples.foot_pitch_rate_radps
        # omega = yaw rate e_z + pitch rate along the foot's (yawed) y axis
        feet[:, :, 3] = -np.sin(yaw) * rate
        feet[:, :, 4] = np.cos(yaw) * rate
        feet[:, :, 5] = samples.foot_yaw_rate_radps
        self.toe_rad = np.array(samples.toe_rad, float)
        self.toe_rate_radps = np.array(samples.toe_rate_radps, float)
        self.cop_m = np.array(samples.cop_m, float)
        # every sample's arrays in a TaskReference's flat layout: one copy per fill
        self.flat = np.empty((n, REFERENCE_SIZE))
        for name, (a, b, _) in REFERENCE_VIEWS.items():
            self.flat[:, a:b] = getattr(self, name).reshape(n, b - a)
        self.swing = [int(k) for k in samples.swing_foot]
        self.swing_phase = np.asarray(samples.swing_phase, float).tolist()
        self.swing_duration_s = np.asarray(samples.swing_duration_s, float).tolist()

    def fill(self, i: int, ref: TaskReference) -> TaskReference:
        """Copy sample i into `ref` (in place)."""
        ref.flat[:] = self.flat[i]
        ref.swing = self.swing[i]
        ref.swing_phase = self.swing_phase[i]
        ref.swing_duration_s = self.swing_duration_s[i]
        return ref


def fill_reference(samples: TaskSamples, i: int, ref: TaskReference) -> TaskReference:
    """Copy sample `i` of a walking pattern into a TaskReference (in place); for many
    samples build one :class:`ReferenceTable`."""
    one = SimpleNamespace(**{name: getattr(samples, name)[i : i + 1] for name in _SAMPLED})
    return ReferenceTable(one).fill(0, ref)


#: The fields of `TaskSamples` a reference reads.
_SAMPLED = (
    "com_pos_m", "com_vel_mps", "torso_yaw_rad", "torso_yaw_rate_radps", "foot_pos_m",
    "foot_vel_mps", "foot_yaw_rad", "foot_pitch_rad", "foot_pitch_rate_radps",
    "foot_yaw_rate_radps", "toe_rad", "toe_rate_radps", "cop_m", "swing_foot", "swing_phase",
    "swing_duration_s",
)  # fmt: skip


def time_grid(t_start_s: float, t_end_s: float, dt_s: float) -> np.ndarray:
    """Integration times t_0 = t_start < ... < t_n = t_end, equal steps but the last."""
    n = int(np.floor((t_end_s - t_start_s) / dt_s + 1e-9))
    t = t_start_s + dt_s * np.arange(n + 1)
    if t_end_s - t[-1] > 1e-9:
        t = np.append(t, t_end_s)
    return t


class RolloutObserver(Protocol):
    """What runs beside the rollout at each integration step i (the prediction's cost and
    verdict, the forward sensitivities of eq. 15).

    `before(i, q_i, ref)` is called before the control law's `velocity(q_i, ref)` (its
    state is then the previous step's), `after(i, q_i, ref, v_i, dt_i)` after it and before
    `advance` (the law's attributes then describe that call; see `ControlLaw`).
    """

    def before(self, i: int, q: np.ndarray, ref: TaskReference) -> None: ...

    def after(
        self, i: int, q: np.ndarray, ref: TaskReference, v: np.ndarray, dt_s: float
    ) -> None: ...


@dataclass
class Rollout:
    """States of a kinematic rollout on the grid `t_s` (n + 1 samples).

    Attributes:
        t_s: The grid [s] (n + 1,).
        q: Pinocchio configurations (n + 1, nq).
        v: The law's velocity qd on each interval (n, nv).
        task_error: w_d - w(q) at each evaluation (n, 18) [m, rad].
        singular_at: The step whose task-space system was singular (the integration stopped
            there: q holds still from it on; v and task_error are not set from it on), or
            None.
    """

    t_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    task_error: np.ndarray
    singular_at: int | None = None


def rollout(
    law: ControlLaw,
    q0: np.ndarray,
    pattern: StepPattern,
    dt_s: float,
    t_end_s: float | None = None,
    *,
    observer: RolloutObserver | None = None,
    reset: bool = False,
) -> Rollout:
    """Integrate the control law over the step of `pattern` from the configuration q0:
    eqs. (13)-(14), `law.velocity` then `law.advance` at each point of the grid.

    Args:
        law: The control law (its state, the swing reference's offset, carries over from
            the last call unless `reset`).
        q0: Initial configuration (nq,).
        pattern: The step's walking pattern.
        dt_s: Integration step [s].
        t_end_s: End of the integration [s]; default the step's end.
        observer: Called at each step, see :class:`RolloutObserver`.
        reset: Start from a reset law (no offset, v_prev = 0), as the prediction does.
    """
    t = time_grid(pattern.t_start_s, pattern.t_end_s if t_end_s is None else t_end_s, dt_s)
    samples = pattern.sample(t[:-1])
    n = t.size - 1
    q = np.empty((n + 1, law.model.nq))
    v = np.empty((n, law.model.nv))
    err = np.empty((n, 18))
    q[0] = q0
    ref = TaskReference()
    table = ReferenceTable(samples)
    if reset:
        law.reset()
    out = Rollout(t, q, v, err)
    # the steps t_{i+1} - t_i as Python floats (the same doubles), the rows' views once
    dts = (t[1:] - t[:-1]).tolist()
    qs = list(q)
    velocity, advance, fill, error = law.velocity, law.advance, table.fill, law.error
    for i in range(n):
        dt, qi = dts[i], qs[i]
        fill(i, ref)
        if observer is not None:
            observer.before(i, qi, ref)
        try:
            vi = velocity(qi, ref, dt)
        except np.linalg.LinAlgError:
            q[i + 1 :] = qi
            out.singular_at = i
            break
        if observer is not None:
            observer.after(i, qi, ref, vi, dt)
        v[i] = vi
        err[i] = error
        qs[i + 1][:] = advance(qi, vi, ref, dt)
    return out
