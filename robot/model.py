"""The Lola robot description: where the MJCF lives and the names the code relies on.

Everything here is read from `sim/assets/lola.xml` or names that file's elements; numbers
that describe the robot (masses, lengths, gains) live only in the MJCF.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from scenes.model import FEET

#: The robot description, shared with the simulation (`sim/assets/lola.xml`): the ideal
#: robot is built from the same file as the simulated one.
LOLA_XML = Path(__file__).resolve().parent.parent / "sim" / "assets" / "lola.xml"

#: The 24 actuated joints in the robot's own order (qpos[7:], qvel[6:], ctrl).
JOINT_NAMES: tuple[str, ...] = (
    "pelvis_rotation",
    "pelvis_adduction",
    *(
        f"{side}_{j}"
        for side in ("right", "left")
        for j in (
            "hip_rotation",
            "hip_adduction",
            "hip_flexion",
            "knee",
            "ankle_adduction",
            "ankle_flexion",
            "toe",
        )
    ),
    *(
        f"{side}_{j}"
        for side in ("right", "left")
        for j in ("shoulder_flexion", "shoulder_adduction", "elbow")
    ),
    "head_pan",
    "head_tilt",
)
N_JOINTS = len(JOINT_NAMES)
ROOT_BODY = "torso"
ROOT_JOINT = "root"
#: The feet in the order of every per-foot array (index 0 left, 1 right): the scene format's.
SIDES = FEET
SOLE_SITES = {"left": "left_sole", "right": "right_sole"}
FOOT_BODIES = {"left": "left_foot", "right": "right_foot"}
TOE_BODIES = {"left": "left_toe", "right": "right_toe"}
#: Collision geoms that may touch the floor (soles of foot and toe segments).
FLOOR_CONTACT_GEOMS = frozenset({"left_foot", "right_foot", "left_toe", "right_toe"})
#: Bodies that carry the upper body's mass (for `model_error.upper_body_mass_scale`).
UPPER_BODY_BODIES = ("torso",)
IMU_SITE = "imu"
HEAD_CAMERA = "head_camera"
TRACKING_CAMERA = "track"
HOME_KEY = "home"


def load_model() -> mujoco.MjModel:
    """The robot alone (no floor), as MuJoCo compiles `lola.xml`."""
    return mujoco.MjModel.from_xml_path(str(LOLA_XML))


def home_qpos(model: mujoco.MjModel | None = None) -> np.ndarray:
    """qpos of the `home` keyframe of the robot alone: (nq,) with the root at the origin's xy."""
    model = model if model is not None else load_model()
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY)
    return model.key_qpos[key].copy()


def home_sole_midpoint(model: mujoco.MjModel | None = None) -> np.ndarray:
    """Point midway between the two sole sites in `home` (robot alone), world frame (3,) [m]."""
    model = model if model is not None else load_model()
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model)
    mujoco.mj_kinematics(model, data)
    return 0.5 * (data.site(SOLE_SITES["left"]).xpos + data.site(SOLE_SITES["right"]).xpos)


#: Servo design per joint group (see sim/assets/README.md): closed-loop natural frequency
#: f [Hz] and damping ratio of the joint servo about the reflected motor inertia (armature).
#: The MJCF's kp = J_r (2 pi f)^2 and kv = 2 zeta J_r (2 pi f); tests check the compiled model.
SERVO_BANDWIDTH_HZ = {
    "pelvis": 12.0,
    "hip_rotation": 12.0,
    "hip_adduction": 12.0,
    "hip_flexion": 12.0,
    "knee": 12.0,
    "ankle": 12.0,
    "toe": 12.0,
    "arm": 10.0,
    "head": 10.0,
}
SERVO_DAMPING_RATIO = 1.0
#: First-order motor dynamics: time constant of the current/velocity loop [s] (MJCF timeconst).
MOTOR_TIME_CONSTANT_S = 0.004


def joint_group(joint_name: str) -> str:
    """The servo design group of a joint (a key of SERVO_BANDWIDTH_HZ)."""
    for group in ("hip_rotation", "hip_adduction", "hip_flexion", "knee", "toe"):
        if joint_name.endswith(group):
            return group
    if "ankle" in joint_name:
        return "ankle"
    if joint_name.startswith("pelvis"):
        return "pelvis"
    if joint_name.startswith("head"):
        return "head"
    return "arm"


#: The controller's period [s]: Lola's real-time controller runs at 1.5 ms; the simulation
#: takes three 0.5 ms MuJoCo steps per tick, the prediction integrates at six ticks.
CONTROL_PERIOD_S = 0.0015


def _sole_outline_m(model: mujoco.MjModel) -> tuple[float, float, float]:
    """(back, front, half width) [m] of a foot's sole (foot and toe segment with the toe
    joint at zero) in its sole frame, read from the left foot's collision boxes in `home`."""
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model)
    mujoco.mj_kinematics(model, data)
    site = data.site(SOLE_SITES["left"])
    r_world_sole = site.xmat.reshape(3, 3)
    xs, ys = [], []
    for body in (FOOT_BODIES["left"], TOE_BODIES["left"]):
        geom = data.geom(body)  # the collision box is named after its body
        half = model.geom_size[geom.id]
        r_sole_geom = r_world_sole.T @ geom.xmat.reshape(3, 3)
        centre = r_world_sole.T @ (geom.xpos - site.xpos)
        extent = np.abs(r_sole_geom) @ half
        xs += [centre[0] - extent[0], centre[0] + extent[0]]
        ys += [centre[1] - extent[1], centre[1] + extent[1]]
    # rounded to 1e-9 m so that the MJCF's decimal sizes come out as written
    return round(-min(xs), 9), round(max(xs), 9), round(0.5 * (max(ys) - min(ys)), 9)


#: The sole's outline in its sole frame [m]: heel behind the sole frame's origin, toe tip
#: ahead of it, half the width (from the MJCF's foot and toe boxes; 0.08, 0.18, 0.06).
SOLE_BACK_M, SOLE_FRONT_M, SOLE_HALF_WIDTH_M = _sole_outline_m(load_model())


def _toe_axis_in_sole_m(model: mujoco.MjModel) -> tuple[float, float]:
    """(forward, up) [m] of the toe joint's axis from the sole frame's origin, in the sole
    frame, read from the left foot in `home` (the toe segment turns about it)."""
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model)
    mujoco.mj_kinematics(model, data)
    site = data.site(SOLE_SITES["left"])
    joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, TOE_BODIES["left"])
    offset = site.xmat.reshape(3, 3).T @ (data.xanchor[joint] - site.xpos)
    return round(float(offset[0]), 9), round(float(offset[2]), 9)


#: The toe joint's axis in the sole frame [m]: this far ahead of the sole frame's origin and
#: this far above the sole (0.11, 0.015). A toe-off turns the foot about this axis while the
#: toe segment stays on the ground.
TOE_AXIS_FORWARD_M, TOE_AXIS_UP_M = _toe_axis_in_sole_m(load_model())
#: The toe joints in the robot's joint order (left, right: the order of SIDES).
TOE_JOINTS = tuple(f"{side}_toe" for side in SIDES)


def _leg_lengths_m(model: mujoco.MjModel) -> tuple[float, float, float, float]:
    """(thigh, shank, ankle above the sole [m], smaller upper limit of the two ankle flexions
    [rad]) of the sagittal leg chain, from the MJCF's body offsets in `home`."""
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model)
    mujoco.mj_kinematics(model, data)

    def anchor(name: str) -> np.ndarray:
        return data.xanchor[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]

    hip, knee, ankle = (anchor(f"left_{j}") for j in ("hip_flexion", "knee", "ankle_flexion"))
    sole = data.site(SOLE_SITES["left"]).xpos
    joint = mujoco.mjtObj.mjOBJ_JOINT
    top = min(
        model.jnt_range[mujoco.mj_name2id(model, joint, f"{s}_ankle_flexion")][1]
        for s in ("left", "right")
    )
    # the chain's lengths do not depend on the joint angles
    return (
        round(float(np.linalg.norm(knee - hip)), 9),
        round(float(np.linalg.norm(ankle - knee)), 9),
        round(float(np.linalg.norm(sole - ankle)), 9),
        float(top),
    )


#: The sagittal leg: thigh and shank [m], the ankle above the sole [m] (0.42, 0.42, 0.085),
#: and the ankle flexion's upper limit (toes up) [rad], the smaller of the two legs'.
THIGH_M, SHANK_M, ANKLE_TO_SOLE_M, ANKLE_FLEXION_MAX_RAD = _leg_lengths_m(load_model())
