"""A pinhole depth camera: intrinsics, depth noise model, depth image to point cloud.

Frames and conventions:

- Image: ``depth_m[v, u]``, row ``v`` counted down from the top, column ``u`` to the right;
  the value is the *planar* depth in [m], the distance along the optical axis (what
  MuJoCo's depth rendering and the Xtion's driver give), not the length of the ray. A pixel
  with no measurement is 0 (the OpenNI convention) or not finite.
- Camera frame: MuJoCo's, x to the right of the image, y up, and the camera looks along
  **-z**. (The OpenCV/ROS optical frame has y down and looks along +z; a point there is
  ``OPTICAL_FROM_CAMERA @ p``.) A pixel (u, v) of depth d is therefore
  ``((u - cx) d / fx, -(v - cy) d / fy, -d)``, so that a camera pose read from the head's
  kinematics in MuJoCo's convention (`cam_xmat`, `cam_xpos` of the `head_camera`) maps it
  to the world directly.
- Camera pose: ``world_from_camera``, a 4x4 homogeneous transform or a pair ``(R, t)``:
  ``p_world = R @ p_camera + t``.

Default camera: the Asus Xtion PRO LIVE on Lola's head, 640 x 480 pixels, about 58 x 45
degrees field of view, depth range 0.8 to 3.5 m (`sim/assets/lola.xml` mounts it with
MuJoCo's fovy = 45 degrees and square pixels, which gives 57.8 degrees horizontally).

Noise model (:func:`noisy_depth`): the published error of structured-light sensors of this
kind (Kinect v1, Xtion) grows with the square of the distance. Nguyen, Izadi and Lovell
(3DIMPVT 2012) fit the Kinect's axial noise as about ``0.0012 + 0.0019 (z - 0.4)^2`` m;
Khoshelham and Elberink (Sensors 2012) report a random error from a few mm at 1 m to about
4 cm at 5 m. We use ``sigma = k z^2`` with ``k = 0.0019 /m`` (approximate, the quadratic
term above): 1.9 mm at 1 m, 7.6 mm at 2 m, 23 mm at 3.5 m. Pixels at depth discontinuities
(the shadow and mixed pixels of a structured-light camera) drop out with a given
probability, and pixels outside the range give no measurement.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from perception.exceptions import PerceptionError
from perception.linalg3 import transform

#: Axial noise coefficient k in sigma = k z^2 [1/m] (approximate, Kinect/Xtion, see above).
DEPTH_NOISE_K_PER_M = 0.0019
#: A jump of the depth between neighbouring pixels above this [m] (plus 3 sigma) is an edge.
EDGE_JUMP_M = 0.05
#: Rotation from MuJoCo's camera frame (y up, looking along -z) to the optical frame.
OPTICAL_FROM_CAMERA = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole depth camera.

    Attributes:
        width_px: Image width W in pixels.
        height_px: Image height H in pixels.
        fx_px: Focal length along u in pixels.
        fy_px: Focal length along v in pixels.
        cx_px: Principal point's column in pixels (the image centre: (W - 1) / 2).
        cy_px: Principal point's row in pixels.
        min_range_m: Nearest valid depth [m].
        max_range_m: Farthest valid depth [m].
    """

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    min_range_m: float
    max_range_m: float

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise PerceptionError(f"CameraIntrinsics.{name} must be an integer >= 1, got "
                                      f"{value!r}")
        for name in ("fx_px", "fy_px"):
            if not getattr(self, name) > 0.0:
                raise PerceptionError(f"CameraIntrinsics.{name} must be > 0, got "
                                      f"{getattr(self, name)!r}")
        if not 0.0 <= self.min_range_m < self.max_range_m:
            raise PerceptionError(
                "CameraIntrinsics: need 0 <= min_range_m < max_range_m, got "
                f"{self.min_range_m!r} and {self.max_range_m!r}"
            )

    @classmethod
    def from_fov(
        cls,
        width_px: int,
        height_px: int,
        hfov_rad: float,
        vfov_rad: float,
        min_range_m: float,
        max_range_m: float,
    ) -> CameraIntrinsics:
        """Intrinsics from the full horizontal and vertical fields of view, with the
        principal point at the image centre."""
        for name, fov in (("hfov_rad", hfov_rad), ("vfov_rad", vfov_rad)):
            if not 0.0 < fov < math.pi:
                raise PerceptionError(f"{name} must be in (0, pi) rad, got {fov!r}")
        return cls(
            width_px=width_px,
            height_px=height_px,
            fx_px=0.5 * width_px / math.tan(0.5 * hfov_rad),
            fy_px=0.5 * height_px / math.tan(0.5 * vfov_rad),
            cx_px=0.5 * (width_px - 1),
            cy_px=0.5 * (height_px - 1),
            min_range_m=min_range_m,
            max_range_m=max_range_m,
        )

    def check_image(self, depth_m: np.ndarray) -> np.ndarray:
        """The depth image as a float array, or an error naming the expected shape."""
        depth = np.asarray(depth_m, dtype=float)
        if depth.shape != (self.height_px, self.width_px):
            raise PerceptionError(
                f"depth image has shape {depth.shape}; these intrinsics need "
                f"(H, W) = ({self.height_px}, {self.width_px})"
            )
        return depth

    def ray_directions(self) -> np.ndarray:
        """Each pixel's ray in the camera frame, scaled to planar depth 1 (z = -1), computed
        once per camera (read-only). # (H, W, 3)"""
        return _ray_directions(self)


@functools.lru_cache(maxsize=8)
def _ray_directions(intrinsics: CameraIntrinsics) -> np.ndarray:
    u = (np.arange(intrinsics.width_px) - intrinsics.cx_px) / intrinsics.fx_px
    v = (np.arange(intrinsics.height_px) - intrinsics.cy_px) / intrinsics.fy_px
    uu, vv = np.meshgrid(u, v)
    rays = np.stack([uu, -vv, -np.ones_like(uu)], axis=-1)
    rays.flags.writeable = False
    return rays


#: The Asus Xtion PRO LIVE: 640 x 480, 58 x 45 degrees, 0.8-3.5 m.
XTION = CameraIntrinsics.from_fov(640, 480, math.radians(58.0), math.radians(45.0), 0.8, 3.5)


def valid_depth_mask(depth_m: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Pixels with a finite measurement inside the camera's range. # (H, W) bool"""
    depth = intrinsics.check_image(depth_m)
    with np.errstate(invalid="ignore"):
        return np.isfinite(depth) & (depth >= intrinsics.min_range_m) & (
            depth <= intrinsics.max_range_m
        )


def depth_to_camera_points(depth_m: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """The valid pixels of a depth image as points in the camera frame (MuJoCo's: x right,
    y up, looking along -z), in [m], row-major pixel order. # (N, 3)

    Pixels that are 0, not finite or outside ``[min_range_m, max_range_m]`` are dropped.
    """
    depth = intrinsics.check_image(depth_m)
    valid = valid_depth_mask(depth, intrinsics)
    return intrinsics.ray_directions()[valid] * depth[valid][:, None]


def pose_matrix(world_from_camera) -> np.ndarray:
    """A camera pose as a 4x4 transform, from a 4x4 array or a pair (R (3, 3), t (3,))."""
    if isinstance(world_from_camera, tuple | list) and len(world_from_camera) == 2:
        rotation = np.asarray(world_from_camera[0], dtype=float)
        translation = np.asarray(world_from_camera[1], dtype=float).reshape(-1)
        if rotation.shape != (3, 3) or translation.shape != (3,):
            raise PerceptionError(
                f"a pose (R, t) needs R of shape (3, 3) and t of shape (3,), got "
                f"{rotation.shape} and {translation.shape}"
            )
        pose = np.eye(4)
        pose[:3, :3] = rotation
        pose[:3, 3] = translation
    else:
        pose = np.asarray(world_from_camera, dtype=float)
        if pose.shape != (4, 4):
            raise PerceptionError(
                f"a pose must be a 4x4 transform or a pair (R, t), got shape {pose.shape}"
            )
    rotation = pose[:3, :3]
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6) or np.linalg.det(
        rotation
    ) < 0.0:
        raise PerceptionError("the pose's rotation is not a rotation matrix (R R^T = I, det 1)")
    return pose


def camera_to_world(points_camera_m: np.ndarray, world_from_camera) -> np.ndarray:
    """Points from the camera frame into the world frame by the camera's pose. # (N, 3)"""
    points = np.asarray(points_camera_m, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise PerceptionError(f"points must have shape (N, 3), got {points.shape}")
    pose = pose_matrix(world_from_camera)
    return transform(points, pose[:3, :3], pose[:3, 3])


def depth_to_world_points(
    depth_m: np.ndarray, intrinsics: CameraIntrinsics, world_from_camera
) -> np.ndarray:
    """The valid pixels of a depth image as world points in [m]. # (N, 3)"""
    return camera_to_world(depth_to_camera_points(depth_m, intrinsics), world_from_camera)


def world_to_pixels(points_world_m: np.ndarray, intrinsics: CameraIntrinsics, world_from_camera):
    """Where world points appear in the image: column u, row v [pixels, fractional] and
    planar depth [m] (negative behind the camera), the inverse of
    :func:`depth_to_world_points`. # (N,), (N,), (N,)"""
    points = np.asarray(points_world_m, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise PerceptionError(f"points must have shape (N, 3), got {points.shape}")
    pose = pose_matrix(world_from_camera)
    camera = transform(points - pose[:3, 3], pose[:3, :3].T)
    depth = -camera[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = intrinsics.fx_px * camera[:, 0] / depth + intrinsics.cx_px
        v = -intrinsics.fy_px * camera[:, 1] / depth + intrinsics.cy_px
    return u, v, depth


def depth_sigma_m(depth_m: np.ndarray, k_per_m: float = DEPTH_NOISE_K_PER_M) -> np.ndarray:
    """Standard deviation of the axial depth noise, ``k z^2`` in [m]."""
    return k_per_m * np.square(depth_m)


def edge_mask(depth_m: np.ndarray, jump_m: float = EDGE_JUMP_M) -> np.ndarray:
    """Pixels beside a depth discontinuity: a 4-neighbour differs by more than ``jump_m``
    plus three noise sigmas of the nearer one, or has no measurement. # (H, W) bool"""
    depth = np.where(np.isfinite(depth_m), depth_m, 0.0)
    edge = np.zeros(depth.shape, dtype=bool)
    for axis in (0, 1):
        a = np.moveaxis(depth, axis, 0)
        lo, hi = a[:-1], a[1:]
        limit = jump_m + 3.0 * depth_sigma_m(np.minimum(lo, hi))
        jump = (np.abs(hi - lo) > limit) | ((lo > 0.0) != (hi > 0.0))
        view = np.moveaxis(edge, axis, 0)
        view[:-1] |= jump
        view[1:] |= jump
    return edge & (depth > 0.0)


def noisy_depth(
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    rng: np.random.Generator,
    k_per_m: float = DEPTH_NOISE_K_PER_M,
    edge_dropout: float = 0.5,
    random_dropout: float = 0.0,
) -> np.ndarray:
    """A true depth image as the sensor would give it, drawn from ``rng``. # (H, W) [m]

    Each valid pixel gets Gaussian noise of sigma ``k z^2`` along its ray (the planar depth
    scales with the range along a ray). Pixels beside a depth discontinuity
    (:func:`edge_mask`, on the true image) drop out with probability ``edge_dropout``, every
    pixel with ``random_dropout``; a dropped pixel and one whose noisy depth leaves
    ``[min_range_m, max_range_m]`` read 0, the driver's "no measurement".
    """
    if not isinstance(rng, np.random.Generator):
        raise PerceptionError(
            f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), got "
            f"{type(rng).__name__}"
        )
    for name, p in (("edge_dropout", edge_dropout), ("random_dropout", random_dropout)):
        if not 0.0 <= p <= 1.0:
            raise PerceptionError(f"{name} is a probability in [0, 1], got {p!r}")
    if not k_per_m >= 0.0:
        raise PerceptionError(f"k_per_m must be >= 0 /m, got {k_per_m!r}")
    depth = intrinsics.check_image(depth_m)
    depth = np.where(np.isfinite(depth), depth, 0.0)
    noisy = depth + rng.standard_normal(depth.shape) * depth_sigma_m(depth, k_per_m)
    dropped = (edge_mask(depth) & (rng.random(depth.shape) < edge_dropout)) | (
        rng.random(depth.shape) < random_dropout
    )
    noisy[dropped | (depth <= 0.0)] = 0.0
    noisy[~valid_depth_mask(noisy, intrinsics)] = 0.0
    return noisy
