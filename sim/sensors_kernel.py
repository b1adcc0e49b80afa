"""Compiled arithmetic of the ankle force/torque sensors (`Sensors.read`).

Per tick and foot the readings are a dozen 3-vector operations (the foot's weight in the
sensor frame, the ground wrench, its moment about the sole point, the world wrench and the
centre of pressure); as numpy calls on 3-vectors their overhead was most of a sensor read
(about 90 us a tick). Here they run as one compiled call with numpy's arithmetic in numpy's
order (3 x 3 products through BLAS as numpy's), so every reading is the same to the bit
(`tests/test_sensors.py` compares them with the numpy formulation).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@njit(cache=True)
def read_wrenches(sensordata, site_xmat, site_xpos, adr, below_mass_kg, below_com_site,
                  gravity, ankle_height_m, contact_force_n, noise, force, torque, cop_foot,
                  loaded, cop):  # fmt: skip
    """The feet's ground wrenches and centres of pressure (`SensorReadings` fields force,
    torque, cop_foot, loaded and cop, written in place; module docstring).

    Args:
        sensordata, site_xmat, site_xpos: MuJoCo's arrays of the tick.
        adr: Per foot (2, 4): the force and torque sensors' addresses, the FT and the sole
            sites.
        below_mass_kg, below_com_site: Mass (2,) and CoM (2, 3) below each sensor.
        noise: 12 (force, torque of the left foot, then the right's) or 0 noise values.
    """
    total_f = 0.0
    moment = np.zeros(3)
    lever = np.array([0.0, 0.0, -ankle_height_m])
    for k in range(2):
        fa, ta, ft, sole_site = adr[k, 0], adr[k, 1], adr[k, 2], adr[k, 3]
        R = site_xmat[ft].reshape(3, 3)
        weight_site = np.dot(R.T, np.array([0.0, 0.0, below_mass_kg[k] * gravity]))
        f_site = -sensordata[fa : fa + 3] + weight_site
        t_site = -sensordata[ta : ta + 3] + _cross(below_com_site[k], weight_site)
        if noise.size:
            f_site = f_site + noise[6 * k : 6 * k + 3]
            t_site = t_site + noise[6 * k + 3 : 6 * k + 6]
        t_sole = t_site - _cross(lever, f_site)
        force[k] = np.dot(R, f_site)
        torque[k] = np.dot(R, t_sole)
        fz = f_site[2]
        sole = site_xpos[sole_site]
        loaded[k] = fz > contact_force_n
        if loaded[k]:
            local = np.array([-t_sole[1] / fz, t_sole[0] / fz, 0.0])
            cop_foot[k] = sole + np.dot(R, local)
            total_f += force[k, 2]
            moment += force[k, 2] * cop_foot[k]
        else:
            cop_foot[k] = sole
    if total_f > 0:
        cop[:] = moment / total_f


__all__ = ["read_wrenches"]
