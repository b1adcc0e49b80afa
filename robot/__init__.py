"""The ideal robot: what the controller, the prediction and the planner know of Lola.

Names and constants read from the robot's MJCF (`model.py`), the pinocchio model and the
MuJoCo <-> pinocchio state conversion (`kinematics.py`), the kinematic control law of
eqs. (10)-(12) (`control_law.py`) and the swept-sphere collision model it avoids obstacles
with (`collision_model.py`). This package sits below planner, optimizer and sim and imports
none of them.
"""
