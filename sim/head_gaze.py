"""Where the head looks: at the ground ahead on the planned path, as Lola's head does.

The head's pan and tilt joints are outside the control law's task solve
(`robot.control_law.HELD_JOINTS`): the law holds them where the ideal model has them, and
the servos follow the ideal model's joint angles. This module moves those two angles so that
the head camera's optical axis meets the ground `look_ahead_m` ahead along the footstep plan
(a later perception module reads the camera; a low obstacle in front is then in its
picture). The physics changes with it, a little: the head (2 kg) moves, the law's CoM task
and the servos' feed-forward see that through the ideal model.

The gaze point, once per step (:meth:`HeadGaze.aim`, from the step's pattern): the path is
the polyline through the midpoint of the feet at the step's start, the midpoint after each
planned foothold of the horizon, then the goal, and on beyond the goal along its yaw. The
point `look_ahead_m` along it from the start is where the gaze begins, the point as far
from the midpoint after the step (the path's first vertex) where it ends; over the step the
point moves linearly in time between the two, so the look-ahead stays about constant as the
body walks on.

Per tick (:meth:`HeadGaze.point`, a few dozen operations on Python floats, no array
allocated; about 6 us): the pan and tilt that put the optical axis through the gaze
point, from the ideal model's upper-body pose (the tilt pivot lies on the upper body's z
axis, the camera on the head's x axis `camera_up_m` above the pivot), clamped to the
ranges of `HeadGazeConfig` (inside the joints' margined ranges) and followed by a
first-order lag of `time_constant_s` whose rate is limited to `max_rate_rad_s`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from robot.model import CONTROL_PERIOD_S, HEAD_CAMERA, JOINT_NAMES, load_model
from scenes import Pose2D
from sim.exceptions import SimulationError

#: Indices of the head joints in the ideal model's q (pinocchio; MuJoCo's qpos has them at
#: the same index).
PAN_Q = 7 + JOINT_NAMES.index("head_pan")
TILT_Q = 7 + JOINT_NAMES.index("head_tilt")


@dataclass(frozen=True)
class HeadGazeConfig:
    """The gaze law's parameters.

    Attributes:
        look_ahead_m: How far ahead along the path the gaze point lies [m].
        tilt_min_rad: Most downward tilt [rad] (head_tilt: +: up; the joint's margined
            range is -46..6 degrees).
        tilt_max_rad: Most upward tilt [rad].
        pan_limit_rad: Largest pan either side [rad] (the margined range is +-108 degrees).
        time_constant_s: The lag with which the head follows its target [s].
        max_rate_rad_s: The fastest the head turns, pan and tilt each [rad/s].
    """

    look_ahead_m: float = 2.0
    tilt_min_rad: float = math.radians(-44.0)
    tilt_max_rad: float = 0.0
    pan_limit_rad: float = math.radians(60.0)
    time_constant_s: float = 0.15
    max_rate_rad_s: float = math.radians(60.0)

    def __post_init__(self) -> None:
        if not self.look_ahead_m > 0:
            raise SimulationError(f"look_ahead_m must be > 0, got {self.look_ahead_m}")
        if not self.tilt_min_rad <= self.tilt_max_rad:
            raise SimulationError(
                f"tilt_min_rad ({self.tilt_min_rad}) must not exceed tilt_max_rad "
                f"({self.tilt_max_rad})"
            )
        if not (self.time_constant_s > 0 and self.max_rate_rad_s > 0):
            raise SimulationError(
                f"time_constant_s and max_rate_rad_s must be > 0, got {self.time_constant_s}, "
                f"{self.max_rate_rad_s}"
            )


@dataclass(frozen=True)
class HeadGeometry:
    """Where the head's joints and camera sit (read from lola.xml).

    Attributes:
        pivot_height_m: The tilt joint above the upper body's origin, along its z [m]
            (the pan joint lies on the same axis).
        camera_up_m: The camera's optical axis above the tilt joint, in the head frame [m].
    """

    pivot_height_m: float
    camera_up_m: float

    @classmethod
    def from_model(cls, model: mujoco.MjModel | None = None) -> HeadGeometry:
        """Read from the robot alone (`robot.model.load_model`) unless `model` is given."""
        model = load_model() if model is None else model
        pan = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "head_pan_link")
        head = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "head")
        cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, HEAD_CAMERA)
        pivot = float(model.body_pos[pan][2] + model.body_pos[head][2])
        return cls(pivot_height_m=pivot, camera_up_m=float(model.cam_pos[cam][2]))


def gaze_angles(
    pivot_m, yaw_rad: float, target_m, camera_up_m: float
) -> tuple[float, float]:
    """(pan, tilt) [rad] that put the optical axis through `target_m` (world (3,) [m]) from
    the tilt pivot `pivot_m` (world (3,) [m]) of an upright upper body with yaw `yaw_rad`."""
    dx, dy = target_m[0] - pivot_m[0], target_m[1] - pivot_m[1]
    dz = target_m[2] - pivot_m[2]
    pan = math.remainder(math.atan2(dy, dx) - yaw_rad, math.tau)
    d2 = dx * dx + dy * dy
    along = math.sqrt(max(d2 + dz * dz - camera_up_m * camera_up_m, 1e-12))
    tilt = math.atan2(dz, math.sqrt(d2)) - math.atan2(camera_up_m, along)
    return pan, tilt


def path_points_m(feet: dict, footholds, goal: Pose2D) -> np.ndarray:
    """The path a gaze follows (module docstring), (n, 3) world [m]: the midpoint of `feet`
    ({"left": Foothold, "right": Foothold}), the midpoint after each of the `footholds` in
    turn, then the goal."""
    feet = dict(feet)
    pts = [_midpoint(feet)]
    for f in footholds:
        feet[f.foot] = f
        pts.append(_midpoint(feet))
    pts.append((goal.x, goal.y, pts[-1][2]))
    return np.array(pts, dtype=float)


def _midpoint(feet: dict) -> tuple[float, float, float]:
    a, b = feet["left"], feet["right"]
    return 0.5 * (a.x + b.x), 0.5 * (a.y + b.y), 0.5 * (a.z + b.z)


def point_along(points_m: np.ndarray, s_m: float, beyond_yaw_rad: float) -> np.ndarray:
    """The point `s_m` [m] along the polyline `points_m` (n, 3), measured horizontally; past
    its end, on along `beyond_yaw_rad` from the last point. (3,) [m]."""
    for a, b in zip(points_m[:-1], points_m[1:], strict=True):
        length = math.hypot(b[0] - a[0], b[1] - a[1])
        if s_m <= length:
            return a + (b - a) * (s_m / length)
        s_m -= length
    end = points_m[-1]
    return end + s_m * np.array([math.cos(beyond_yaw_rad), math.sin(beyond_yaw_rad), 0.0])


class HeadGaze:
    """Moves the ideal model's head joints to look at the ground ahead (module docstring)."""

    def __init__(
        self,
        config: HeadGazeConfig = HeadGazeConfig(),
        dt_s: float = CONTROL_PERIOD_S,
        geometry: HeadGeometry | None = None,
    ) -> None:
        self.config = config
        self.geometry = HeadGeometry.from_model() if geometry is None else geometry
        self.dt_s = dt_s
        # the step's gaze: from point 0 at t0 to point 1 at t1 (floats: the tick reads them)
        self._g0 = self._g1 = (0.0, 0.0, 0.0)
        self._t0, self._inv_duration = 0.0, 0.0
        # what the tick reads, as plain floats
        self._lag = 1.0 - math.exp(-dt_s / config.time_constant_s)
        self._max_step = config.max_rate_rad_s * dt_s
        self._pivot_height_m = self.geometry.pivot_height_m
        self._camera_up_m = self.geometry.camera_up_m
        self._pan_limit = config.pan_limit_rad
        self._tilt_range = (config.tilt_min_rad, config.tilt_max_rad)

    def aim(self, pattern, goal: Pose2D) -> None:
        """The gaze of the step `pattern` (a `planner.walking_pattern.StepPattern`; a stop
        pattern has no steps) walking to `goal`."""
        ahead = self.config.look_ahead_m
        pts = path_points_m(pattern.state.feet, [s.foothold for s in pattern.steps], goal)
        first = math.hypot(pts[1][0] - pts[0][0], pts[1][1] - pts[0][1]) if pattern.steps else 0.0
        self._g0 = tuple(point_along(pts, ahead, goal.yaw).tolist())
        self._g1 = tuple(point_along(pts, first + ahead, goal.yaw).tolist())
        self._t0 = pattern.t_start_s
        duration = pattern.t_end_s - pattern.t_start_s
        self._inv_duration = 1.0 / duration if duration > 0 else 0.0

    def gaze_point(self, t_s: float) -> tuple[float, float, float]:
        """The gaze point at sim time `t_s` [s] (world [m])."""
        a = (t_s - self._t0) * self._inv_duration
        a = 0.0 if a < 0.0 else (1.0 if a > 1.0 else a)
        (x0, y0, z0), (x1, y1, z1) = self._g0, self._g1
        return x0 + a * (x1 - x0), y0 + a * (y1 - y0), z0 + a * (z1 - z0)

    def targets(self, q: np.ndarray, t_s: float) -> tuple[float, float]:
        """The clamped (pan, tilt) [rad] that look at the gaze point from the ideal model's
        pose `q` (pinocchio: base position, quaternion x, y, z, w, joints) at `t_s` [s]."""
        bx, by, bz, x, y, z, w = q[:7].tolist()
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        h = self._pivot_height_m  # along the upper body's z axis (R's third column)
        pivot = (bx + h * 2.0 * (x * z + w * y), by + h * 2.0 * (y * z - w * x),
                 bz + h * (1.0 - 2.0 * (x * x + y * y)))  # fmt: skip
        return self.clamp(*gaze_angles(pivot, yaw, self.gaze_point(t_s), self._camera_up_m))

    def clamp(self, pan: float, tilt: float) -> tuple[float, float]:
        """(pan, tilt) [rad] clamped to the config's ranges."""
        lim = self._pan_limit
        pan = -lim if pan < -lim else (lim if pan > lim else pan)
        lo, hi = self._tilt_range
        return pan, (lo if tilt < lo else (hi if tilt > hi else tilt))

    def point(self, q: np.ndarray, t_s: float) -> None:
        """One control tick: move q's head joints (in place) towards their targets."""
        pan, tilt = self.targets(q, t_s)
        lag, top = self._lag, self._max_step
        for i, target in ((PAN_Q, pan), (TILT_Q, tilt)):
            angle = q[i].item()
            step = lag * (target - angle)
            q[i] = angle + (-top if step < -top else (top if step > top else step))
