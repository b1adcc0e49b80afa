"""The ZMP of a whole-body motion, from the full multibody model (pinocchio).

For a motion q(t) with velocities and accelerations, the rate of the centroidal momentum
(linear dp/dt and angular dL/dt about the CoM) gives the point on the floor plane z = p_z
about which gravity and inertia forces have no horizontal moment:

    p_x = c_x - ((c_z - p_z) F_x + dL_y/dt) / F_z,   p_y = c_y - ((c_z - p_z) F_y - dL_x/dt) / F_z

with F = dp/dt + m g e_z. This is the check of a walking pattern's reference CoP against
the real dynamics of the planned whole-body motion.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

GRAVITY = 9.81


def multibody_zmp(
    model: pin.Model,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    p_z: float = 0.0,
    data: pin.Data | None = None,
) -> np.ndarray:
    """ZMP (x, y) [m] on the plane z = p_z of the motion state (q, v, a) (pinocchio)."""
    data = data if data is not None else model.createData()
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
    c = data.com[0]
    mass = data.mass[0]
    f = data.dhg.linear + np.array([0.0, 0.0, mass * GRAVITY])
    dL = data.dhg.angular
    h = c[2] - p_z
    return np.array([c[0] - (h * f[0] + dL[1]) / f[2], c[1] - (h * f[1] - dL[0]) / f[2]])


def zmp_along(model: pin.Model, q: np.ndarray, dt_s: float, p_z: float = 0.0) -> np.ndarray:
    """ZMP (n - 2, 2) of a configuration sequence q (n, nq) sampled every dt_s [s].

    Velocities and accelerations by central differences on the configuration manifold;
    the result belongs to the interior samples 1..n-2.
    """
    data = model.createData()
    n = q.shape[0]
    vel = np.array([pin.difference(model, q[i], q[i + 1]) / dt_s for i in range(n - 1)])
    out = np.empty((n - 2, 2))
    for i in range(1, n - 1):
        v = 0.5 * (vel[i - 1] + vel[i])
        a = (vel[i] - vel[i - 1]) / dt_s
        out[i - 1] = multibody_zmp(model, q[i], v, a, p_z, data)
    return out
