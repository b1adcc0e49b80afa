"""Obstacles from a head RGB-D camera's depth image, as on the real robot (methods note 5).

The stages, one module each, in the order a frame goes through them:

- :mod:`perception.depth_cloud`: the camera's intrinsics, its depth noise model, the depth
  image to a point cloud in the camera frame and then in the world frame.
- :mod:`perception.cloud_filters`: voxel-grid downsampling and range/box crops.
- :mod:`perception.floor_ransac`: the floor (and optionally further planes) by RANSAC.
- :mod:`perception.clustering`: Euclidean clusters of what is left.
- :mod:`perception.volume_fit`: each cluster as a `scenes.Obstacle` (box, vertical cylinder,
  capsule or sphere) that contains all of its points.
- :mod:`perception.obstacle_map`: what was seen, kept, merged over views and carved free.

:mod:`perception.containment` tests points against an obstacle's volume,
:mod:`perception.raycast` renders analytic depth images of obstacles (tests, benchmark) and
:mod:`perception.pipeline` runs one frame through the stages.

The package receives arrays only (a depth image, a camera pose from the robot's own
kinematics): it imports `scenes` for `Obstacle` and never the simulator, so it can never
read MuJoCo's true poses.
"""
