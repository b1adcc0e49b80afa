import os

# Offscreen rendering without a display; must be set before mujoco/dm_control are imported.
os.environ.setdefault("MUJOCO_GL", "egl")
