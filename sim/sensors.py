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
from sim.sensors_kernel import read_wrenches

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
        self._adr = np.array(
            [[self._force[k], self._torque[k], self._ft_sites[k], self._sole_sites[k]]
             for k in range(2)], dtype=np.intp,
        )  # fmt: skip
        self._below_mass = np.array(self._below_mass_kg)
        self._below_com = np.array(self._below_com_site, dtype=float)
        f, t, g = self.FORCE_NOISE_N, self.TORQUE_NOISE_NM, self.GYRO_NOISE_RADPS
        self._noise_scale = np.repeat([f, t, f, t, g], 3)  # the order read() draws them in
        self._no_noise = np.zeros(0)  # without an rng: no noise added at all
        self._noise = np.zeros(self._noise_scale.size)  # this tick's noise
        # compile (or load) the kernel now, not in the episode's first tick
        read_wrenches(np.zeros(model.nsensordata), np.zeros((model.nsite, 9)),
                      np.zeros((model.nsite, 3)), self._adr, self._below_mass, self._below_com,
                      self._gravity, self._ankle_height_m, CONTACT_FORCE_N, np.zeros(15)[:12],
                      *(np.zeros((2, 3)) for _ in range(3)), np.zeros(2, bool),
                      np.zeros(3))  # fmt: skip

    def read(self, data: mujoco.MjData) -> SensorReadings:
        """The readings of this tick (`readings`, overwritten in place): the ankle wrenches
        (`sim/sensors_kernel.py`), the IMU and the encoders, with the seeded noise."""
        r = self.readings
        s = data.sensordata
        noise = self._no_noise
        if self.rng is not None:  # drawn in the order of the feet, force then torque, gyro
            # normal(0, scale) is scale * standard_normal(), the same draws to the bit; one
            # fill into a buffer costs a fifth of the broadcasting call
            noise = self._noise
            self.rng.standard_normal(out=noise)
            noise *= self._noise_scale
        read_wrenches(s, data.site_xmat, data.site_xpos, self._adr, self._below_mass,
                      self._below_com, self._gravity, self._ankle_height_m, CONTACT_FORCE_N,
                      noise[:12], r.force_n, r.torque_nm, r.cop_foot_m, r.loaded,
                      r.cop_m)  # fmt: skip
        q = s[self._quat : self._quat + 4]
        mujoco.mju_quat2Mat(r.torso_rot.reshape(-1), q)
        r.gyro_radps[:] = s[self._gyro : self._gyro + 3]
        if self.rng is not None:
            r.gyro_radps += noise[12:]
        r.joints_rad[:] = data.qpos[self._qadr :]
        return r
