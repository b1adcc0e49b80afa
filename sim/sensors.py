"""The robot's simulated sensors, read the way the real robot's software reads them.

- 6-axis force/torque sensors at the ankles (site `*_ankle_ft`, foot frame): the ground
  reaction wrench of each foot, and from it the foot's centre of pressure (CoP).
- IMU in the upper body (site `imu`): orientation (quaternion), angular rate, acceleration.
- Joint encoders: qpos of the joints.
The stabiliser sees only these, never MuJoCo's internal state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from robot.model import SIDES as FEET  # index 0 left, 1 right in per-foot arrays
from sim.scene_builder import ROBOT_PREFIX

#: Below this vertical force [N] a foot counts as unloaded (its CoP is undefined).
CONTACT_FORCE_N = 30.0


@dataclass
class SensorReadings:
    """One sample of the sensors (world frame unless stated)."""

    force_n: np.ndarray = field(
        default_factory=lambda: np.zeros((2, 3))
    )  # ground force on each foot, world
    torque_nm: np.ndarray = field(
        default_factory=lambda: np.zeros((2, 3))
    )  # about the sole point, world
    cop_foot_m: np.ndarray = field(
        default_factory=lambda: np.zeros((2, 3))
    )  # each foot's CoP, world
    loaded: np.ndarray = field(default_factory=lambda: np.zeros(2, bool))
    cop_m: np.ndarray = field(default_factory=lambda: np.zeros(3))  # whole-robot CoP (ZMP), world
    torso_rot: np.ndarray = field(default_factory=lambda: np.eye(3))  # R_world_torso from the IMU
    gyro_radps: np.ndarray = field(default_factory=lambda: np.zeros(3))  # in the IMU frame
    joints_rad: np.ndarray = field(default_factory=lambda: np.zeros(24))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for 3-vectors (np.cross costs ~100 us a call in numpy 2)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


class Sensors:
    """Reads `SensorReadings` from MuJoCo's sensor data of a composed scene."""

    #: Standard deviations of the seeded measurement noise (the seed's use in an episode).
    FORCE_NOISE_N = 2.0
    TORQUE_NOISE_NM = 0.2
    GYRO_NOISE_RADPS = 0.005

    def __init__(self, model: mujoco.MjModel, rng: np.random.Generator | None = None):
        self.rng = rng

        def adr(name: str) -> int:
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, ROBOT_PREFIX + name)
            if sid < 0:
                raise KeyError(f"sensor '{name}' missing from the model")
            return int(model.sensor_adr[sid])

        self._force = [adr(f"{f}_ankle_force") for f in FEET]
        self._torque = [adr(f"{f}_ankle_torque") for f in FEET]
        self._quat = adr("imu_orientation")
        self._gyro = adr("imu_gyro")
        self._ft_sites = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ROBOT_PREFIX + f"{f}_ankle_ft")
            for f in FEET
        ]
        self._sole_sites = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ROBOT_PREFIX + f"{f}_sole")
            for f in FEET
        ]
        # the ankle site lies this far above the sole, along the foot's z axis [m]
        self._ankle_height_m = float(
            model.site_pos[self._ft_sites[0]][2] - model.site_pos[self._sole_sites[0]][2]
        )
        # Like a calibrated FT sensor, the readings are corrected for the weight of what lies
        # below the sensor (foot and toe segment): their mass [kg] and CoM in the site frame.
        self._below_mass_kg, self._below_com_site = [], []
        for site in self._ft_sites:
            body = int(model.site_bodyid[site])
            mass = float(model.body_subtreemass[body])
            com = model.body_ipos[body] * model.body_mass[body]
            for child in range(model.nbody):
                if model.body_parentid[child] == body and child != body:
                    com = (
                        com
                        + (model.body_pos[child] + model.body_ipos[child]) * model.body_mass[child]
                    )
            self._below_mass_kg.append(mass)
            self._below_com_site.append(com / mass - model.site_pos[site])
        self._gravity = float(-model.opt.gravity[2])
        self._qadr = 7
        self.readings = SensorReadings()

    def read(self, data: mujoco.MjData) -> SensorReadings:
        r = self.readings
        s = data.sensordata
        total_f = 0.0
        moment = np.zeros(3)
        for k in range(2):
            R = data.site_xmat[self._ft_sites[k]].reshape(3, 3)
            # MuJoCo's force/torque sensor: the wrench the shank exerts on the foot, in the
            # site frame. The ground wrench on the foot is its negative plus the weight
            # of foot and toe (quasi-static).
            weight_site = R.T @ np.array([0.0, 0.0, self._below_mass_kg[k] * self._gravity])
            f_site = -s[self._force[k] : self._force[k] + 3] + weight_site
            t_site = -s[self._torque[k] : self._torque[k] + 3] + _cross(
                self._below_com_site[k], weight_site
            )
            if self.rng is not None:
                f_site = f_site + self.rng.normal(0.0, self.FORCE_NOISE_N, 3)
                t_site = t_site + self.rng.normal(0.0, self.TORQUE_NOISE_NM, 3)
            h = self._ankle_height_m
            # moment about the sole point below the ankle: t_sole = t_site - r x f, r = (0,0,-h)
            t_sole = t_site - _cross(np.array([0.0, 0.0, -h]), f_site)
            r.force_n[k] = R @ f_site
            r.torque_nm[k] = R @ t_sole
            fz = f_site[2]
            sole = data.site_xpos[self._sole_sites[k]]
            r.loaded[k] = fz > CONTACT_FORCE_N
            if r.loaded[k]:
                local = np.array([-t_sole[1] / fz, t_sole[0] / fz, 0.0])
                r.cop_foot_m[k] = sole + R @ local
                total_f += r.force_n[k][2]
                moment += r.force_n[k][2] * r.cop_foot_m[k]
            else:
                r.cop_foot_m[k] = sole
        if total_f > 0:
            r.cop_m[:] = moment / total_f
        q = s[self._quat : self._quat + 4]
        mujoco.mju_quat2Mat(r.torso_rot.reshape(-1), q)
        r.gyro_radps[:] = s[self._gyro : self._gyro + 3]
        if self.rng is not None:
            r.gyro_radps += self.rng.normal(0.0, self.GYRO_NOISE_RADPS, 3)
        r.joints_rad[:] = data.qpos[self._qadr :]
        return r
