"""Walking pattern generation: w_d(t) = traj(w_d,cur, p_wp), the paper's eq. (1).

From the planned state at the start of a step (`PatternState`, w_d,cur) and a parameter set
per step (`StepParams`, p_wp: foothold, step time, movement parameters p_mv), the task-space
references of the step: CoM position, upper-body orientation, both feet's poses, and the
reference CoP, with their time derivatives.

Timing of a step (`StepParams.step_time_s` = T_step): a double-support phase (the CoP moves
from where it was to the stance foot; `double_support_fraction` of T_step, longer for the
first step from standing), then the single-support phase in which the swing foot moves from
its lift-off pose to the foothold along cubic splines (`planner/swing_spline.py`). A step
ends at touch-down, which is where the next step's plan starts.

Horizontal CoM: three-mass model (trunk + one mass per leg) solved by collocation
(`planner/com_collocation.py`) over the step and the next steps of the horizon, followed by
a virtual stop (the CoP moves to the middle of the last two footholds and the robot stands
still): the boundary condition at the end of the horizon. Leg masses move rigidly with the
feet (a point fixed in the sole frame, taken from the robot model in `home`).

CoM height: piecewise quintic per step (`planner/com_height.py`) from the height at the step
start to the stance sole's height + H at the step's end.

Upper body: yaw = the mean of the two feet's yaws, roll and pitch zero.

The inputs (`WalkingConfig`, `MassModel`, `MovementParams`, `StepParams`, `PatternState`)
are defined in `planner/pattern_inputs.py` and re-exported here.

Movement parameters p_mv of a step (`MovementParams`): the swing foot's three vertical and
three sagittal control-point offsets (dz_j, dy_j; see `SwingFootTrajectory`) and H. The
paper's reduced set (n_opt = 3), one `planner.swing_parameters.SwingParameters`, maps to
them with the fixed factors of `planner.swing_parameters` (`MovementParams.from_swing`): dz
is the middle vertical offset, dy the middle sagittal offset; `StepParams.swing` reads it
back.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from planner.com_collocation import (
    natural_end_state,
    solve_three_mass,
    trunk_from_com,
)
from planner.com_height import CoMHeightProfile
from planner.exceptions import PlanningError
from planner.foot_pitch import (
    swing_pitch_values,
    swing_toe_angle,
    toe_off_angle,
    toe_off_offset_m,
)
from planner.footstep_plan import Foothold, other_foot
from planner.pattern_inputs import (
    MassModel,
    MovementParams,
    PatternState,
    StepParams,
    WalkingConfig,
    standing_state,
    support_point,
    transform_state,
)
from planner.swing_spline import SwingFootTrajectory
from robot.model import SIDES as FEET  # index 0 left, 1 right in per-foot arrays


@dataclass
class TaskSamples:
    """Task-space references sampled at times t (n samples), world frame.

    Feet arrays are indexed [sample, foot] with foot 0 = left, 1 = right.
    """

    t_s: np.ndarray  # (n,) episode time [s]
    com_pos_m: np.ndarray  # (n, 3)
    com_vel_mps: np.ndarray  # (n, 3)
    com_acc_mps2: np.ndarray  # (n, 3)
    torso_yaw_rad: np.ndarray  # (n,)
    torso_yaw_rate_radps: np.ndarray  # (n,)
    foot_pos_m: np.ndarray  # (n, 2, 3)
    foot_vel_mps: np.ndarray  # (n, 2, 3)
    foot_yaw_rad: np.ndarray  # (n, 2)
    foot_yaw_rate_radps: np.ndarray  # (n, 2)
    cop_m: np.ndarray  # (n, 2) reference CoP
    in_contact: np.ndarray  # (n, 2) bool: foot on the ground (planned)
    swing_foot: np.ndarray  # (n,) int: 0 left, 1 right swinging, -1 none
    swing_phase: np.ndarray  # (n,) progress of the swing in [0, 1] (0 when none)
    swing_duration_s: np.ndarray  # (n,) duration of the current swing [s] (1 when none)
    foot_pitch_rad: np.ndarray  # (n, 2) toe down positive, about the foot's own y axis
    foot_pitch_rate_radps: np.ndarray  # (n, 2)
    toe_rad: np.ndarray  # (n, 2) toe joint angle (toe segment up from the foot positive)
    toe_rate_radps: np.ndarray  # (n, 2)


class _FeetSamples(NamedTuple):
    """The feet's references at n times (`StepPattern._feet`): pos, vel, acc (n, 2, 3) of the
    sole frames [m, m/s, m/s^2]; yaw, yaw_rate, yaw_acc (n, 2); contact (n, 2) bool (planned
    on the ground); pitch, pitch_rate (n, 2) toe down positive; toe, toe_rate (n, 2): the
    toe joints' angles [rad] and rates [rad/s]."""

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    yaw_acc: np.ndarray
    contact: np.ndarray
    pitch: np.ndarray
    pitch_rate: np.ndarray
    toe: np.ndarray
    toe_rate: np.ndarray


@dataclass
class _Phase:
    t0: float
    t1: float
    kind: str  # "double" | "single" | "hold"
    cop0: np.ndarray
    cop1: np.ndarray
    swing: str | None = None
    lift_off: Foothold | None = None
    touch_down: Foothold | None = None
    movement: MovementParams | None = None
    swing_traj_cache: dict = field(default_factory=dict)


def _pose4(f: Foothold) -> tuple[float, float, float, float]:
    return (f.x, f.y, f.z, f.yaw)


def _lift_off_pose4(ph: _Phase) -> tuple[float, float, float, float]:
    """Where the swing of phase `ph` starts: the lift-off foothold, turned about the toe
    axis by the step's toe-off angle."""
    f, angle = ph.lift_off, ph.movement.toe_off_rad
    if angle <= 0.0:
        return _pose4(f)
    off, _ = toe_off_offset_m(np.array([angle]))
    fwd, up = float(off[0, 0]), float(off[0, 1])
    return (f.x + fwd * np.cos(f.yaw), f.y + fwd * np.sin(f.yaw), f.z + up, f.yaw)


class StepPattern:
    """The walking pattern of one step (plus the horizon it was planned over).

    Built by :func:`traj`. `sample(t)` gives the references at episode times `t` in
    [t_start, t_end] of this step (the controller samples the 1.5 ms grid, the prediction
    the 9 ms grid); `horizon_samples` the whole horizon, for plots and recordings.
    """

    def __init__(
        self,
        state: PatternState,
        steps: Sequence[StepParams],
        config: WalkingConfig,
        masses: MassModel,
        *,
        stop_at_end: bool = True,
    ) -> None:
        if not steps:
            raise PlanningError("traj needs at least one step")
        self.config = config
        self.masses = masses
        self.state = state
        self.steps = tuple(steps)
        self._phases: list[_Phase] = []
        feet = dict(state.feet)
        t = state.time_s
        cop = np.asarray(state.support_point_m, float)
        heights_t = [t]
        heights_h, heights_sole = [], []
        for i, step in enumerate(self.steps):
            swing = step.foothold.foot
            stance = other_foot(swing)
            t_ds = (
                config.first_double_support_s
                if (i == 0 and state.standing)
                else config.double_support_fraction * step.step_time_s
            )
            t_ss = (1.0 - config.double_support_fraction) * step.step_time_s
            t_ds, t_ss = config.quantize(t_ds), config.quantize(t_ss)
            cop_st = support_point(feet[stance], config)
            self._phases.append(_Phase(t, t + t_ds, "double", cop, cop_st))
            self._phases.append(
                _Phase(
                    t + t_ds,
                    t + t_ds + t_ss,
                    "single",
                    cop_st,
                    cop_st,
                    swing=swing,
                    lift_off=feet[swing],
                    touch_down=step.foothold,
                    movement=step.movement,
                )
            )
            t += t_ds + t_ss
            heights_t.append(t)
            heights_h.append(step.movement.com_height_m)
            heights_sole.append(feet[stance].z)
            feet[swing] = step.foothold
            cop = cop_st
            if i == 0:
                self.t_start_s = state.time_s
                self.t_end_s = t
                self.t_swing_start_s = state.time_s + t_ds
                self.swing_foot = swing
                self.end_feet = dict(feet)
        mid = 0.5 * (support_point(feet["left"], config) + support_point(feet["right"], config))
        if stop_at_end:
            t_stop = config.quantize(config.stop_double_support_s)
            self._phases.append(_Phase(t, t + t_stop, "double", cop, mid))
            t += t_stop
            if config.stop_hold_s > 0:
                self._phases.append(_Phase(t, t + config.stop_hold_s, "hold", mid, mid))
                t += config.stop_hold_s
        self.t_horizon_end_s = t
        self.final_feet = feet
        self._height = CoMHeightProfile(
            np.array(heights_t),
            float(state.com_pos_m[2]),
            np.array(heights_h),
            np.array(heights_sole),
        )
        self._solve_horizontal(state)

    # ----------------------------------------------------------------------------------
    def _knots(self) -> np.ndarray:
        parts = []
        for ph in self._phases:
            n = max(2, int(np.ceil((ph.t1 - ph.t0) / self.config.knot_spacing_s - 1e-9)))
            parts.append(np.linspace(ph.t0, ph.t1, n + 1)[:-1])
        parts.append(np.array([self._phases[-1].t1]))
        return np.concatenate(parts)

    def _feet(self, t: np.ndarray) -> _FeetSamples:
        """The feet's references at t (see :class:`_FeetSamples`)."""
        n = t.size
        f = _FeetSamples(
            pos=np.empty((n, 2, 3)),
            vel=np.zeros((n, 2, 3)),
            acc=np.zeros((n, 2, 3)),
            yaw=np.empty((n, 2)),
            yaw_rate=np.zeros((n, 2)),
            yaw_acc=np.zeros((n, 2)),
            contact=np.ones((n, 2), bool),
            pitch=np.zeros((n, 2)),
            pitch_rate=np.zeros((n, 2)),
            toe=np.zeros((n, 2)),
            toe_rate=np.zeros((n, 2)),
        )
        feet = dict(self.state.feet)
        # Before/at each phase, feet hold their last foothold unless swinging.
        assigned = np.zeros(n, bool)
        for j, ph in enumerate(self._phases):
            in_ph = (t >= ph.t0) & (t < ph.t1) & ~assigned
            if ph is self._phases[-1]:
                in_ph |= (t >= ph.t1) & ~assigned
            idx = np.nonzero(in_ph)[0]
            if idx.size:
                for k, foot in enumerate(FEET):
                    fh = feet[foot]
                    f.pos[idx, k] = (fh.x, fh.y, fh.z)
                    f.yaw[idx, k] = fh.yaw
                if ph.kind == "single":
                    self._swing_samples(ph, t, idx, f)
                elif j + 1 < len(self._phases) and self._phases[j + 1].kind == "single":
                    self._toe_off_samples(ph, self._phases[j + 1], t, idx, f)
                assigned[idx] = True
            if ph.kind == "single":
                feet[ph.swing] = ph.touch_down
        # times before the first phase
        early = ~assigned
        if np.any(early):
            for k, foot in enumerate(FEET):
                fh = self.state.feet[foot]
                f.pos[early, k] = (fh.x, fh.y, fh.z)
                f.yaw[early, k] = fh.yaw
        return f

    @staticmethod
    def _swing_samples(ph: _Phase, t: np.ndarray, idx: np.ndarray, f: _FeetSamples) -> None:
        """The swing foot's references in single support phase `ph` at t[idx]."""
        k = FEET.index(ph.swing)
        mv = ph.movement
        tau = t[idx] - ph.t0
        swing_s = ph.t1 - ph.t0
        traj = SwingFootTrajectory(_lift_off_pose4(ph), _pose4(ph.touch_down), swing_s, tau)
        st = traj.evaluate(mv.vertical_m, mv.sagittal_m)
        f.pos[idx, k] = st.pos_world_m
        f.vel[idx, k] = st.vel_world_mps
        f.acc[idx, k] = st.acc_world_mps2
        f.yaw[idx, k] = st.yaw_rad
        f.yaw_rate[idx, k] = st.yaw_rate_radps
        f.yaw_acc[idx, k] = st.yaw_acc_radps2
        f.contact[idx, k] = False
        if mv.pitch_rad > 0.0 or mv.toe_off_rad > 0.0:
            values = swing_pitch_values(
                mv.pitch_rad, mv.toe_off_rad, traj.spline.control_fractions
            )
            f.pitch[idx, k] = traj.basis.pos_basis @ values
            f.pitch_rate[idx, k] = traj.basis.vel_basis @ values
            f.toe[idx, k], f.toe_rate[idx, k] = swing_toe_angle(
                tau / swing_s, swing_s, mv.toe_off_rad
            )

    @staticmethod
    def _toe_off_samples(
        ph: _Phase, nxt: _Phase, t: np.ndarray, idx: np.ndarray, f: _FeetSamples
    ) -> None:
        """The lifting foot's toe-off in double support phase `ph` before the swing `nxt`."""
        angle = nxt.movement.toe_off_rad
        if angle <= 0.0:
            return
        k = FEET.index(nxt.swing)
        th, th_rate = toe_off_angle(t[idx], ph.t0, ph.t1, angle)
        off, d_off = toe_off_offset_m(th)
        yaw = nxt.lift_off.yaw
        heading = np.array([np.cos(yaw), np.sin(yaw)])
        f.pos[idx, k, 0:2] += off[:, 0:1] * heading
        f.pos[idx, k, 2] += off[:, 1]
        f.vel[idx, k, 0:2] += (d_off[:, 0] * th_rate)[:, None] * heading
        f.vel[idx, k, 2] += d_off[:, 1] * th_rate
        f.pitch[idx, k] = th
        f.pitch_rate[idx, k] = th_rate
        f.toe[idx, k] = th
        f.toe_rate[idx, k] = th_rate

    def _legs(self, feet: _FeetSamples):
        """Leg mass positions, velocities, accelerations (n, 2, 3) from `_feet(t)`'s result."""
        pos, vel, acc, yaw, yr, ya = (
            feet.pos, feet.vel, feet.acc, feet.yaw, feet.yaw_rate, feet.yaw_acc
        )
        o = np.asarray(self.masses.leg_point_sole_m)
        c, s = np.cos(yaw), np.sin(yaw)
        off = np.stack([c * o[0] - s * o[1], s * o[0] + c * o[1], np.full_like(c, o[2])], -1)
        # d/dt of Rz(yaw) o: yaw_rate * e_z x off
        perp = np.stack([-off[..., 1], off[..., 0], np.zeros_like(c)], -1)
        leg_pos = pos + off
        leg_vel = vel + yr[..., None] * perp
        leg_acc = acc + ya[..., None] * perp - (yr**2)[..., None] * off * np.array([1, 1, 0])
        return leg_pos, leg_vel, leg_acc

    def _cop(self, t: np.ndarray) -> np.ndarray:
        out = np.empty((t.size, 2))
        assigned = np.zeros(t.size, bool)
        for ph in self._phases:
            sel = (t < ph.t1) & ~assigned
            if ph is self._phases[-1]:
                sel = ~assigned
            if np.any(sel):
                u = np.clip((t[sel] - ph.t0) / (ph.t1 - ph.t0), 0.0, 1.0)[:, None]
                out[sel] = ph.cop0 + u * (ph.cop1 - ph.cop0)
                assigned |= sel
        return out

    def _solve_horizontal(self, state: PatternState) -> None:
        knots = self._knots()
        self.knots_s = knots
        model = self.masses.three_mass()
        feet = self._feet(knots)
        leg_pos, leg_vel, leg_acc = self._legs(feet)
        z = self._height.evaluate(knots)
        cop = np.zeros((knots.size, 3))
        cop[:, :2] = self._cop(knots)
        cop[:, 2] = self._support_height(feet)
        start_pos = trunk_from_com(model, state.com_pos_m[:2], leg_pos[0, :, :2])
        start_vel = trunk_from_com(model, state.com_vel_mps[:2], leg_vel[0, :, :2])
        end_pos, end_vel = natural_end_state(model, cop[-1], leg_pos[-1], leg_vel[-1])
        self._solution = solve_three_mass(
            model,
            knots,
            cop,
            z.z_m,
            z.zdd_mps2,
            leg_pos,
            leg_acc,
            start_pos=start_pos,
            start_vel=start_vel,
            end_pos=end_pos,
            end_vel=end_vel,
        )

    @staticmethod
    def _support_height(feet) -> np.ndarray:
        """Height of the reference CoP's plane: the lower of the supporting soles [m]."""
        z = np.where(feet.contact, feet.pos[..., 2], np.inf)
        return np.min(z, axis=1)

    # ----------------------------------------------------------------------------------
    def sample(self, t_s: np.ndarray) -> TaskSamples:
        """References at episode times `t_s` (n,) [s]."""
        t = np.atleast_1d(np.asarray(t_s, float))
        t = np.clip(t, self.state.time_s, self.t_horizon_end_s)
        feet = self._feet(t)
        pos, vel, yaw, yr, contact = feet.pos, feet.vel, feet.yaw, feet.yaw_rate, feet.contact
        leg_pos, leg_vel, leg_acc = self._legs(feet)
        com = self._solution.com(
            t, leg_pos=leg_pos[..., :2], leg_vel=leg_vel[..., :2], leg_acc=leg_acc[..., :2]
        )
        h = self._height.evaluate(t)
        com_pos = np.column_stack([com.pos, h.z_m])
        com_vel = np.column_stack([com.vel, h.zd_mps])
        com_acc = np.column_stack([com.acc, h.zdd_mps2])
        dyaw = np.mod(yaw[:, 1] - yaw[:, 0] + np.pi, 2.0 * np.pi) - np.pi
        torso_yaw = yaw[:, 0] + 0.5 * dyaw
        torso_rate = 0.5 * (yr[:, 0] + yr[:, 1])
        return TaskSamples(
            t_s=t,
            com_pos_m=com_pos,
            com_vel_mps=com_vel,
            com_acc_mps2=com_acc,
            torso_yaw_rad=torso_yaw,
            torso_yaw_rate_radps=torso_rate,
            foot_pos_m=pos,
            foot_vel_mps=vel,
            foot_yaw_rad=yaw,
            foot_yaw_rate_radps=yr,
            foot_pitch_rad=feet.pitch,
            foot_pitch_rate_radps=feet.pitch_rate,
            toe_rad=feet.toe,
            toe_rate_radps=feet.toe_rate,
            cop_m=self._cop(t),
            in_contact=contact,
            **self._swing_info(t),
        )

    def _swing_info(self, t: np.ndarray) -> dict:
        foot = np.full(t.size, -1, dtype=int)
        phase = np.zeros(t.size)
        duration = np.ones(t.size)
        for ph in self._phases:
            if ph.kind != "single":
                continue
            sel = (t >= ph.t0) & (t < ph.t1)
            foot[sel] = FEET.index(ph.swing)
            phase[sel] = (t[sel] - ph.t0) / (ph.t1 - ph.t0)
            duration[sel] = ph.t1 - ph.t0
        return {"swing_foot": foot, "swing_phase": phase, "swing_duration_s": duration}

    def control_times(self, dt_s: float) -> np.ndarray:
        """The tick times of this step on a grid of period `dt_s` [s], t_start <= t < t_end."""
        n = int(round((self.t_end_s - self.t_start_s) / dt_s))
        return self.t_start_s + dt_s * np.arange(n)

    def end_state(self) -> PatternState:
        """w_d,cur of the next step: the planned state at this step's touch-down."""
        s = self.sample(np.array([self.t_end_s]))
        return PatternState(
            time_s=self.t_end_s,
            com_pos_m=s.com_pos_m[0].copy(),
            com_vel_mps=s.com_vel_mps[0].copy(),
            feet=dict(self.end_feet),
            support_point_m=s.cop_m[0].copy(),
            standing=False,
        )

    def horizon_samples(self, dt_s: float = 0.02) -> TaskSamples:
        return self.sample(np.arange(self.state.time_s, self.t_horizon_end_s + 1e-9, dt_s))


def traj(
    state: PatternState,
    steps: Sequence[StepParams],
    config: WalkingConfig,
    masses: MassModel,
    *,
    stop_at_end: bool = True,
) -> StepPattern:
    """Eq. (1): the pattern of the step `steps[0]` from the planned state `state`.

    `steps[1:]` are the following steps of the horizon (the CoM plan looks ahead over them);
    with `stop_at_end` the horizon ends in a stop over the last two footholds.
    """
    return StepPattern(state, steps, config, masses, stop_at_end=stop_at_end)


def stop_pattern(state: PatternState, config: WalkingConfig, masses: MassModel) -> StepPattern:
    """A pattern that brings the CoM to rest over the middle of the feet (no step)."""
    return _StopPattern(state, config, masses)


class _StopPattern(StepPattern):
    def __init__(self, state: PatternState, config: WalkingConfig, masses: MassModel) -> None:
        self.config = config
        self.masses = masses
        self.state = state
        self.steps = ()
        feet = dict(state.feet)
        mid = 0.5 * (support_point(feet["left"], config) + support_point(feet["right"], config))
        t = state.time_s
        self._phases = [
            _Phase(
                t,
                t + config.stop_double_support_s,
                "double",
                np.asarray(state.support_point_m, float),
                mid,
            ),
            _Phase(
                t + config.stop_double_support_s,
                t + config.stop_double_support_s + max(config.stop_hold_s, 0.2),
                "hold",
                mid,
                mid,
            ),
        ]
        self.t_start_s = t
        self.t_end_s = self._phases[-1].t1
        self.t_swing_start_s = self.t_end_s
        self.swing_foot = None
        self.end_feet = feet
        self.final_feet = feet
        self.t_horizon_end_s = self.t_end_s
        h = config.com_height_m + min(feet["left"].z, feet["right"].z)
        self._height = CoMHeightProfile(
            np.array([t, self.t_end_s]),
            float(state.com_pos_m[2]),
            np.array([h - 0.0]),
            None,
        )
        self._solve_horizontal(state)


__all__ = [
    "FEET",
    "MassModel",
    "MovementParams",
    "PatternState",
    "StepParams",
    "StepPattern",
    "TaskSamples",
    "WalkingConfig",
    "standing_state",
    "stop_pattern",
    "support_point",
    "traj",
    "transform_state",
]
