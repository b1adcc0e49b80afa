"""sim/joint_monitor.py: the largest excursion of each joint past its margined range."""

import math
from types import SimpleNamespace

import numpy as np

from robot.model import JOINT_NAMES
from scenes import load_scene, resolve_scene
from sim.joint_monitor import JointRangeMonitor
from sim.scene_builder import compile_scene


def test_the_excess_is_the_running_maximum_past_either_end_of_the_margined_range():
    """Against numpy's max(q - hi, lo - q) kept over ticks, bit for bit, with joints inside,
    past the lower and past the upper end; worst() names the joint and its degrees."""
    model = compile_scene(load_scene(resolve_scene("flat"))).model
    monitor = JointRangeMonitor(model)
    assert len(set(monitor.qpos_adr.tolist())) == len(JOINT_NAMES)
    rng = np.random.default_rng(4)
    expected = np.full(len(JOINT_NAMES), -np.inf)
    data_qpos = np.zeros(model.nq)
    for n in range(50):
        span = monitor.hi - monitor.lo
        q = monitor.lo + span * rng.uniform(-0.05, 1.05, span.size)  # some outside
        data_qpos[monitor.qpos_adr] = q
        monitor.update(SimpleNamespace(qpos=data_qpos))
        expected = np.maximum(expected, np.maximum(q - monitor.hi, monitor.lo - q))
        assert np.array_equal(monitor.excess_rad, expected), n
    j = int(np.argmax(expected))
    assert monitor.worst() == {"joint": JOINT_NAMES[j], "deg": round(math.degrees(expected[j]), 3)}
    assert expected.max() > 0.0  # some joint went past its range
