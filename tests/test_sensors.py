"""The ankle sensors' compiled arithmetic (sim/sensors_kernel.py) gives the numpy
formulation's readings to the bit, with and without the seeded noise, on the ticks of the
robot standing down onto the floor and rocking from foot to foot."""

from __future__ import annotations

import mujoco
import numpy as np

from scenes import load_scene, resolve_scene
from sim.scene_builder import compile_scene, reset
from sim.sensors import CONTACT_FORCE_N, Sensors
from sim.sensors_kernel import read_wrenches


def _cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def numpy_wrenches(sensors: Sensors, data, rng):
    """force, torque, cop_foot, loaded, cop as `Sensors.read` computed them in numpy."""
    s = data.sensordata
    force, torque, cop_foot = np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3))
    loaded, cop = np.zeros(2, bool), None
    total_f, moment = 0.0, np.zeros(3)
    for k in range(2):
        fa, ta, ft, sole_site = sensors._adr[k]
        R = data.site_xmat[ft].reshape(3, 3)
        weight_site = R.T @ np.array([0.0, 0.0, sensors._below_mass[k] * sensors._gravity])
        f_site = -s[fa : fa + 3] + weight_site
        t_site = -s[ta : ta + 3] + _cross(sensors._below_com[k], weight_site)
        if rng is not None:
            f_site = f_site + rng.normal(0.0, Sensors.FORCE_NOISE_N, 3)
            t_site = t_site + rng.normal(0.0, Sensors.TORQUE_NOISE_NM, 3)
        t_sole = t_site - _cross(np.array([0.0, 0.0, -sensors._ankle_height_m]), f_site)
        force[k] = R @ f_site
        torque[k] = R @ t_sole
        fz = f_site[2]
        sole = data.site_xpos[sole_site]
        loaded[k] = fz > CONTACT_FORCE_N
        if loaded[k]:
            cop_foot[k] = sole + R @ np.array([-t_sole[1] / fz, t_sole[0] / fz, 0.0])
            total_f += force[k][2]
            moment += force[k][2] * cop_foot[k]
        else:
            cop_foot[k] = sole
    if total_f > 0:
        cop = moment / total_f
    gyro_noise = rng.normal(0.0, Sensors.GYRO_NOISE_RADPS, 3) if rng is not None else 0.0
    return force, torque, cop_foot, loaded, cop, gyro_noise


def test_the_compiled_readings_are_numpys_to_the_bit():
    sm = compile_scene(load_scene(resolve_scene("flat")))
    model = sm.model
    data = mujoco.MjData(model)
    Sensors(model)  # compiles the kernel
    compiled = len(read_wrenches.signatures)
    for seed in (None, 4):
        reset(sm, data)  # standing in home, the servos holding it
        sensors = Sensors(model, None if seed is None else np.random.default_rng(seed))
        rng = None if seed is None else np.random.default_rng(seed)
        loaded = 0
        for tick in range(400):
            data.xfrc_applied[1, 1] = 60.0 * np.sin(tick / 40.0)  # rock from foot to foot
            for _ in range(3):
                mujoco.mj_step(model, data)
            cop_before = sensors.readings.cop_m.copy()
            r = sensors.read(data)
            force, torque, cop_foot, is_loaded, cop, gyro_noise = numpy_wrenches(
                sensors, data, rng
            )
            for got, want in ((r.force_n, force), (r.torque_nm, torque),
                              (r.cop_foot_m, cop_foot), (r.loaded, is_loaded)):  # fmt: skip
                assert np.array_equal(got, want), tick
                assert np.array_equal(np.signbit(got), np.signbit(want)), tick
            assert np.array_equal(r.cop_m, cop_before if cop is None else cop), tick
            gyro = data.sensordata[sensors._gyro : sensors._gyro + 3] + gyro_noise
            assert np.array_equal(r.gyro_radps, gyro), tick
            loaded += int(is_loaded.sum())
        assert loaded > 200, "the feet were hardly ever loaded"
    assert len(read_wrenches.signatures) == compiled, "a read compiled another signature"
