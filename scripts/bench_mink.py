"""The controller tick beside mink's `solve_ik` on the same references (issue 14 item 4).

One `paper_experiment` episode (`--no-optimize --deterministic`, no recording) runs the
controller as `lola run` does and keeps each tick's task reference and wall time; the ticks
with an active collision pair are marked. Then mink (an optional extra: `pip install -e
".[bench]"`) follows the same references on the same Lola model (`sim/assets/lola.xml`), one
`solve_ik` per 1.5 ms tick with the same tasks: the CoM (`ComTask`), the upper body's
orientation (`FrameTask` on `torso`, no position cost), both soles' 6D poses (`FrameTask` on
the sole sites), a weak posture pull to `home` whose toe entries follow the reference's toe
angles (`PostureTask`), and the hard joint limits of every joint, toes included
(`ConfigurationLimit`), solved by daqp. A mink tick is setting the targets, `solve_ik` and
`integrate_inplace`. mink has no collision avoidance in this comparison; the controller's
tick includes its own.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

#: The episode whose ticks are compared.
MINK_SCENE = "paper_experiment"
#: mink's task costs: the tasks as hard as the controller's (unit), the posture weak.
TASK_COST = 1.0
POSTURE_COST = 1e-3
#: Levenberg-Marquardt damping of mink's solve (its examples use 1e-3 for humanoids).
MINK_DAMPING = 1e-3


def mink_installed() -> bool:
    try:
        import daqp  # noqa: F401
        import mink  # noqa: F401
    except ImportError:
        return False
    return True


def controller_ticks(
    scene_name: str = MINK_SCENE, time_limit_s: float | None = None
) -> tuple[list, np.ndarray, np.ndarray]:
    """(each tick's TaskReference copy, each tick's wall time [s], whether a collision pair
    was active in it) of the episode (module docstring), cut at `time_limit_s` if given."""
    import sim.controller as controller
    from optimizer.step_optimizer import StepOptimizerConfig
    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    refs, times, active = [], [], []
    tick = controller.WholeBodyController.tick

    def timed_tick(self, ref):
        t0 = time.perf_counter()
        out = tick(self, ref)
        times.append(time.perf_counter() - t0)
        refs.append(ref.copy())
        active.append(self.law.h_coll > 0.0)  # a pair inside the activation distance
        return out

    controller.WholeBodyController.tick = timed_tick
    try:
        with tempfile.TemporaryDirectory(prefix="lola_bench_mink_") as tmp:
            options = EpisodeOptions(
                out_dir=Path(tmp),
                progress=False,
                record=False,
                optimizer=StepOptimizerConfig(optimize=False, deterministic=True),
                time_limit_s=time_limit_s,
            )
            run_episode(load_scene(resolve_scene(scene_name)), options)
    finally:
        controller.WholeBodyController.tick = tick
    return refs, np.array(times), np.array(active)


def mink_ticks(refs: list, dt_s: float) -> tuple[np.ndarray, float]:
    """(wall time [s] of each mink tick following `refs` (module docstring), the largest
    distance of a sole from its reference over the ticks [m]: that mink tracks them)."""
    import mink
    import mujoco

    from robot.model import HOME_KEY, JOINT_NAMES, LOLA_XML, SOLE_SITES, TOE_JOINTS

    model = mujoco.MjModel.from_xml_path(str(LOLA_XML))
    configuration = mink.Configuration(model)
    configuration.update_from_keyframe(HOME_KEY)
    com = mink.ComTask(cost=TASK_COST)
    torso = mink.FrameTask("torso", "body", position_cost=0.0, orientation_cost=TASK_COST)
    soles = [
        mink.FrameTask(SOLE_SITES[side], "site", position_cost=TASK_COST,
                       orientation_cost=TASK_COST)  # fmt: skip
        for side in ("left", "right")
    ]
    posture = mink.PostureTask(model, cost=POSTURE_COST)
    posture.set_target_from_configuration(configuration)
    posture_target = posture.target_q.copy()
    toes = [model.jnt_qposadr[model.joint(j).id] for j in TOE_JOINTS]
    assert len(JOINT_NAMES) == model.nu
    tasks = [com, torso, *soles, posture]
    limits = [mink.ConfigurationLimit(model)]
    times = np.empty(len(refs))
    sites = [model.site(SOLE_SITES[side]).id for side in ("left", "right")]
    worst_m = 0.0
    for i, ref in enumerate(refs):
        t0 = time.perf_counter()
        com.set_target(ref.com_pos_m)
        torso.set_target(mink.SE3.from_rotation(mink.SO3.from_matrix(ref.torso_rot)))
        for k, task in enumerate(soles):
            rotation = mink.SO3.from_matrix(ref.foot_rot[k])
            task.set_target(mink.SE3.from_rotation_and_translation(rotation, ref.foot_pos_m[k]))
        posture_target[toes] = ref.toe_rad
        posture.set_target(posture_target)
        v = mink.solve_ik(configuration, tasks, dt_s, "daqp", MINK_DAMPING, limits=limits)
        configuration.integrate_inplace(v, dt_s)
        times[i] = time.perf_counter() - t0
        error = configuration.data.site_xpos[sites] - ref.foot_pos_m
        worst_m = max(worst_m, float(np.max(np.linalg.norm(error, axis=1))))
    return times, worst_m


def tick_comparison(
    log=print, scene_name: str = MINK_SCENE, time_limit_s: float | None = None
) -> dict:
    """`tick_us` of the controller (median; p95 over ticks with an active pair) and
    `mink_tick_us` (median; None when mink is not installed), from one run."""
    from robot.model import CONTROL_PERIOD_S

    refs, ours, active = controller_ticks(scene_name, time_limit_s)
    out = {
        "scene": scene_name,
        "ticks": len(refs),
        "tick_us": 1e6 * float(np.median(ours)),
        "tick_active_pair_p95_us": 1e6 * float(np.percentile(ours[active], 95))
        if active.any()
        else None,
        "ticks_with_active_pair": int(active.sum()),
        "mink_tick_us": None,
    }
    log(f"controller tick on {scene_name}: median {out['tick_us']:.1f} us over {len(refs)} "
        f"ticks, {out['ticks_with_active_pair']} with an active collision pair")  # fmt: skip
    if not mink_installed():
        log("mink is not installed: no mink_tick_us (pip install -e '.[bench]' adds it)")
        return out
    mink, worst_m = mink_ticks(refs, CONTROL_PERIOD_S)
    out["mink_tick_us"] = 1e6 * float(np.median(mink))
    out["mink_sole_error_max_m"] = worst_m
    log(f"mink solve_ik on the same references: median {out['mink_tick_us']:.1f} us (soles "
        f"at most {1e3 * worst_m:.1f} mm from their references)")  # fmt: skip
    return out


__all__ = ["controller_ticks", "mink_installed", "mink_ticks", "tick_comparison"]
