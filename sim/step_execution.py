"""Executing a planned step in MuJoCo: the control ticks, then the touch-down.

Every control tick (`robot.model.CONTROL_PERIOD_S`, 1.5 ms): the pattern's sample is the
task reference; the stabiliser modifies it from the simulated sensors; the moving
obstacles' mocap bodies go to pos + v t (t: the sim time at the start of the tick) and the
controller's collision model is told the same pose, so the whole-body avoidance and the
collision monitor (which reads MuJoCo's geometry) see where the obstacle is; the head's
gaze (`sim.head_gaze`) sets the ideal model's head joints; the controller integrates
eq. (10) on the ideal model and sets the servo targets; the scene's pushes act on the upper
body; MuJoCo takes its physics steps; the collision monitor, the
recording and the video look at the result; the end conditions decide whether the ticks
go on. This is the hot loop: it allocates nothing new and binds what it uses once per step.

At touch-down the swing foot's landing error is measured and the plan is moved onto where
the landed foot (the next stance foot) really is (localisation), and so is the ideal model;
at the next lift-off once more onto where that foot has settled (`sim.lift_off_localisation`).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from optimizer.rollout import ReferenceTable
from planner.walking_pattern import PatternState, StepPattern, transform_state
from robot.model import CONTROL_PERIOD_S
from sim.end_conditions import EndConditions
from sim.episode_setup import VIDEO_FPS, EpisodeSetup
from sim.lift_off_localisation import (
    LiftOffShift,
    anchor_motion,
    lift_off_index,
    measure_shift,
    shift_end_state,
    shift_samples,
    stands_flat,
)
from sim.summary import EpisodeTrace


def run_ticks(
    setup: EpisodeSetup,
    trace: EpisodeTrace,
    ends: EndConditions,
    plan,
    pattern: StepPattern,
    commands_pending: bool,
) -> LiftOffShift | None:
    """Execute `pattern` (of the planning unit's StepPlan `plan`) tick by tick until it ends
    or an end condition stops it (`commands_pending`: a scene command is still to come).
    Returns the localisation at lift-off applied to it (None: it had no swing)."""
    model, data, n_sub = setup.model, setup.data, setup.n_sub
    law, controller, ref = setup.law, setup.controller, setup.ref
    sensors, stabilizer, monitor = setup.sensors, setup.stabilizer, setup.monitor
    motion = setup.motion
    recorder, renderer, torso, pushes = setup.recorder, setup.renderer, setup.torso, setup.pushes
    head = setup.head
    tick_times, com_err2 = trace.tick_times, trace.com_err2
    obstacles_moving = motion.active
    times = pattern.control_times(CONTROL_PERIOD_S)
    samples = pattern.sample(times)
    table = ReferenceTable(samples)
    stabilizer.start_step(pattern)
    i_lift = lift_off_index(samples) if setup.options.lift_off_localisation else None
    shift = None
    for i in range(times.size):
        t = float(times[i])
        if i == i_lift:
            foot = 1 - int(samples.swing_foot[i])
            xpos, xmat = (
                data.site_xpos[setup.sole_sites[foot]],
                data.site_xmat[setup.sole_sites[foot]],
            )
            if stands_flat(xpos, xmat, float(samples.foot_pos_m[i, foot, 2])):
                shift = measure_shift(samples, i, xpos, xmat)
                controller.re_anchor(shift.yaw_rad, shift.t_xy_m)
                shift_samples(samples, i, shift)
                table = ReferenceTable(samples)
                if trace.steps:
                    trace.steps[-1]["lift_off_shift_m"] = round(shift.stance_offset_m, 5)
        table.fill(i, ref)
        readings = sensors.read(data)
        stabilizer.update(t, ref, samples, i, readings)
        # moving obstacles to where they are at this tick (MuJoCo and the controller)
        motion.move(data, float(data.time), (law.collision,))
        if head is not None:  # the head's joints in the ideal model, outside the law's solve
            head.point(controller.q, t)
        w0 = time.perf_counter()
        ctrl = controller.tick(ref)
        tick_times.append(time.perf_counter() - w0)
        data.ctrl[:] = ctrl
        if pushes:
            force = np.zeros(3)
            for t0, t1, fvec in pushes:
                if t0 <= data.time < t1:
                    force += fvec
            data.xfrc_applied[torso, :3] = force
        for _ in range(n_sub):
            mujoco.mj_step(model, data)
        monitor.update(data.time, data)
        setup.joints.update(data)
        com = data.subtree_com[torso]
        # |com - ref|^2 as numpy's sum of squares gives it (three terms, left to right)
        (cx, cy, cz), (rx, ry, rz) = com.tolist(), samples.com_pos_m[i].tolist()
        com_err2.append((cx - rx) * (cx - rx) + (cy - ry) * (cy - ry) + (cz - rz) * (cz - rz))
        if recorder is not None:
            _record_tick(recorder, law, data, samples, i, readings, com, setup.sole_sites)
        if renderer is not None and data.time >= trace.next_frame_t:
            trace.frames.append(renderer.render(data, camera="track"))
            trace.next_frame_t += 1.0 / VIDEO_FPS
        if ends.after_tick(data, plan, commands_pending, obstacles_moving):
            break
    return shift


def _record_tick(recorder, law, data, samples, i: int, readings, com, sole_sites) -> None:
    """One tick to the recording (which samples every `log_every_s`): the robot's geoms,
    the closest pairs of the controller's collision model, CoM, CoP, forces, soles."""
    recorder.log_robot(data.time, data)
    res = law.distances
    if res is not None and law.collision is not None:
        recorder.log_distances(
            data.time,
            res.names,
            res.p1,
            res.p2,
            res.distance_m,
            law.config.activation_distance_m,
        )
    recorder.log_tick(
        data.time,
        com=com,
        com_ref=samples.com_pos_m[i],
        cop=readings.cop_m,
        cop_ref=samples.cop_m[i],
        left_force=readings.force_n[0],
        right_force=readings.force_n[1],
        left_sole=data.site_xpos[sole_sites[0]],
        right_sole=data.site_xpos[sole_sites[1]],
    )


def touch_down(
    setup: EpisodeSetup,
    trace: EpisodeTrace,
    plan,
    pattern: StepPattern,
    shift: LiftOffShift | None = None,
) -> PatternState:
    """After a walking step: the landing error, the explicit footstep consumed, and the
    state the next step is planned from (with the step's lift-off localisation `shift`),
    moved (with the ideal model) onto where the landed foot really is."""
    data = setup.data
    f = plan.params[0].foothold
    site = data.site(f"lola/{f.foot}_sole")
    trace.foothold_err.append(float(np.hypot(site.xpos[0] - f.x, site.xpos[1] - f.y)))
    setup.footsteps.step_taken()
    state = shift_end_state(pattern.end_state(), shift)
    ideal = state.feet[f.foot]
    dyaw, t_xy = anchor_motion((ideal.x, ideal.y), ideal.yaw, site.xpos, site.xmat)
    state = transform_state(state, dyaw, t_xy)
    setup.controller.re_anchor(dyaw, t_xy)
    return state
