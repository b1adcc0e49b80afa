"""Whether numba's cache holds the project's compiled kernels (the CLI says so before a
first run compiles them, about a minute on this project's 2-core machine, which would
otherwise pass without a word).

numba writes each compiled kernel next to its module, ``<package>/__pycache__/<module>.
<function>-<line>.py<version>.nbi`` (the index) and ``.nbc`` files; a module without any index
has not been compiled here yet (an edited module's kernels also recompile, silently: the
check is a hint, not a guarantee).

numba checks only the calling kernel's own source file: a kernel that calls a compiled
function of another module (``robot.numeric_kernels``' solves, ``box_gap`` of
``robot.broadphase_kernel`` in ``sim.monitor_cull_kernel``, ``sim.support_share``'s
``right_share`` in ``sim.stabilizer_kernel``, ``planner.footprint_kernels``'
``placeable_steps`` and ``planner.astar_cost_kernel``'s ``child_costs`` in
``planner.expansion_kernel``) keeps its cached code when only the callee changes. After
editing such a callee, delete the callers' ``__pycache__/*.nbi`` and ``*.nbc`` files (or
all of them).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

#: The modules with numba kernels (`cache=True`).
KERNEL_MODULES = (
    "optimizer.cost",
    "planner.astar_cost_kernel",
    "planner.candidate_kernel",
    "planner.expansion_kernel",
    "planner.footprint_kernels",
    "planner.step_over_kernel",
    "robot.broadphase_kernel",
    "robot.control_law_kernel",
    "robot.numeric_kernels",
    "robot.rotation_kernel",
    "robot.task_jacobian_kernel",
    "sim.joint_monitor",
    "sim.sensors_kernel",
    "sim.monitor_cull_kernel",
    "sim.servo_feedforward_kernel",
    "sim.stabilizer_kernel",
    "sim.support_share",
)


def uncompiled_modules() -> list[str]:
    """The kernel modules of which numba's cache holds no compiled function."""
    missing = []
    for name in KERNEL_MODULES:
        spec = importlib.util.find_spec(name)
        source = Path(spec.origin) if spec is not None and spec.origin else None
        if source is None or not any(
            (source.parent / "__pycache__").glob(f"{source.stem}.*.nbi")
        ):
            missing.append(name)
    return missing


__all__ = ["KERNEL_MODULES", "uncompiled_modules"]
