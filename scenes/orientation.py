"""Orientation of scene obstacles as unit quaternions (w, x, y, z), world frame.

Shared by everything that poses an obstacle: the MuJoCo scene, the ideal robot's collision
model and the recording.
"""

from __future__ import annotations

import numpy as np

from scenes.model import Obstacle


def yaw_quat_wxyz(yaw: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by `yaw` [rad] about world z."""
    return np.array([np.cos(yaw / 2.0), 0.0, 0.0, np.sin(yaw / 2.0)])


def quat_mul_wxyz(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def quat_z_to_axis_wxyz(axis: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) rotating +z onto the unit vector `axis`."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    z = np.array([0.0, 0.0, 1.0])
    c = float(np.dot(z, axis))
    if c < -1.0 + 1e-12:
        return np.array([0.0, 1.0, 0.0, 0.0])
    v = np.cross(z, axis)
    q = np.array([1.0 + c, *v])
    return q / np.linalg.norm(q)


def obstacle_quat_wxyz(obstacle: Obstacle) -> np.ndarray:
    """Orientation of an obstacle's geom: its axis (cylinder, capsule) then its yaw."""
    q_yaw = yaw_quat_wxyz(obstacle.yaw)
    if obstacle.shape in ("cylinder", "capsule"):
        return quat_mul_wxyz(q_yaw, quat_z_to_axis_wxyz(np.asarray(obstacle.axis)))
    return q_yaw
