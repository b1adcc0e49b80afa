"""The code's structure, checked with `ast` so that what issue 8 cleaned up cannot come back.

- Packages form layers that only point down: scenes (the data every layer reads, and the
  project's base error), perception (depth images to obstacles: it may read scenes only),
  robot (the ideal robot), planner, optimizer, sim, scripts.
- perception imports no simulator, no robot model and no collision library: it receives
  arrays (a depth image, a camera pose from the robot's kinematics), never MuJoCo's poses.
- No circle of module imports (lazy imports inside functions count too).
- No module reaches into another's private names: no `x._name` with x other than `self` or
  `cls`, no `from m import _name` from another module.
- Functions stay under 80 lines and modules under 600, outside a short allowlist.
- Bad input, scene, planning and usage problems raise the project's errors (under
  `scenes.exceptions.LolaError`), not bare ValueError/RuntimeError; the programmer-error
  checks that may stay bare are listed.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: The layers, lowest first: a package may import only packages listed before it.
LAYERS = ("scenes", "perception", "robot", "planner", "optimizer", "sim", "scripts")
#: Third-party packages perception must not import (it gets arrays, not the simulator).
PERCEPTION_FORBIDDEN = ("mujoco", "dm_control", "pinocchio", "coal")

MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 600
#: Modules allowed past MAX_MODULE_LINES, with the reason (at most 3).
LONG_MODULES: dict[str, str] = {}
#: Functions allowed past MAX_FUNCTION_LINES ("module:qualified name"), with the reason; the
#: three allowlists together hold at most 3 entries.
LONG_FUNCTIONS: dict[str, str] = {}

#: Bare ValueError/RuntimeError raises that are programmer-error checks (a wrong array
#: shape or argument passed between the project's own modules), "module:function".
PROGRAMMER_ERROR_CHECKS: frozenset[str] = frozenset(
    {
        # sim: the monitor's and recorder's options (set by the episode, not by a user), the
        # floor and robot geoms compile_scene and lola.xml make, a shape the scene parser
        # accepts but the recorder cannot draw, per-call array shapes, a closed recorder
        "sim.collision_monitor:_check_options",
        "sim.collision_monitor:_check_floor_plane",
        "sim.recording:_check_sampling",
        "sim.recording:EpisodeRecorder._check_open",
        "sim.recording_scene:check_robot_geoms",
        "sim.recording_scene:obstacle_archetype",
        "sim.recording_steps:footsteps_archetype",
        "sim.recording_steps:log_plan",
    }
)


def _modules() -> dict[str, Path]:
    out = {}
    for package in LAYERS:
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()
TREES = {name: ast.parse(path.read_text(), filename=str(path)) for name, path in MODULES.items()}


def _imports(name: str, tree: ast.AST) -> list[tuple[str, list[str], int]]:
    """(module imported, names taken from it, line) for every import in the module."""
    out = []
    package = name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((alias.name, [], node.lineno) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join([*base, node.module] if node.module else base)
            else:
                module = node.module or ""
            out.append((module, [alias.name for alias in node.names], node.lineno))
    return out


def _project_module(module: str) -> str | None:
    """The project module an import names (the longest known prefix), or None."""
    parts = module.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in MODULES:
            return candidate
        parts.pop()
    return None


def test_packages_only_import_packages_below_them():
    bad = []
    for name, tree in TREES.items():
        layer = LAYERS.index(name.split(".")[0])
        for module, _, line in _imports(name, tree):
            top = module.split(".")[0]
            if top in LAYERS and LAYERS.index(top) > layer:
                bad.append(f"{MODULES[name].relative_to(ROOT)}:{line} imports {module}")
    assert not bad, "imports that point up the layers " + str(LAYERS) + ":\n" + "\n".join(bad)


def test_perception_reads_arrays_not_the_simulator():
    bad = []
    for name, tree in TREES.items():
        if name.split(".")[0] != "perception":
            continue
        for module, _, line in _imports(name, tree):
            if module.split(".")[0] in PERCEPTION_FORBIDDEN:
                bad.append(f"{MODULES[name].relative_to(ROOT)}:{line} imports {module}")
    assert not bad, "perception must not import " + str(PERCEPTION_FORBIDDEN) + ":\n" + "\n".join(
        bad
    )


def test_no_module_import_cycle():
    graph: dict[str, set[str]] = {name: set() for name in MODULES}
    for name, tree in TREES.items():
        for module, names, _ in _imports(name, tree):
            # `from package import module` imports that module; a package's __init__ runs
            # first for any of its modules, which is Python's doing, not an import edge.
            submodules = {f"{module}.{n}" for n in names if f"{module}.{n}" in MODULES}
            targets = submodules if submodules and len(submodules) == len(names) else (
                submodules | {_project_module(module)}
            )
            graph[name] |= targets - {None, name}
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for succ in sorted(graph[node]):
            if state.get(succ) == 1:
                cycles.append([*stack[stack.index(succ):], succ])
            elif succ not in state:
                visit(succ)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)
    assert not cycles, "module import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_no_private_names_of_other_modules():
    bad = []
    for name, tree in TREES.items():
        rel = MODULES[name].relative_to(ROOT)
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
                and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))
            ):
                bad.append(f"{rel}:{node.lineno} .{node.attr}")
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Name)
                and node.func.id in ("getattr", "setattr", "hasattr", "delattr")
                and len(node.args) >= 2
                and isinstance(node.args[1], ast.Constant)
                and isinstance(node.args[1].value, str)
                and node.args[1].value.startswith("_")
                and not node.args[1].value.startswith("__")
            ):
                bad.append(f"{rel}:{node.lineno} {node.func.id}(..., {node.args[1].value!r})")
        for module, names, line in _imports(name, tree):
            target = _project_module(module)
            if target is None or target == name:
                continue
            for n in names:
                if n.startswith("_") and not n.startswith("__"):
                    bad.append(f"{rel}:{line} imports {n} from {module}")
    assert not bad, "private names used from outside their object or module:\n" + "\n".join(bad)


def _functions(tree: ast.AST):
    """(qualified name, node) of every function and method."""

    def walk(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                q = f"{prefix}{child.name}"
                yield q, child
                yield from walk(child, q + ".")
            elif isinstance(child, ast.ClassDef):
                yield from walk(child, f"{prefix}{child.name}.")
            else:
                yield from walk(child, prefix)

    yield from walk(tree, "")


def test_functions_and_modules_are_short():
    assert len(LONG_MODULES) + len(LONG_FUNCTIONS) <= 3, "the allowlists hold at most 3"
    bad = []
    for name, tree in TREES.items():
        n_lines = len(MODULES[name].read_text().splitlines())
        if n_lines > MAX_MODULE_LINES and name not in LONG_MODULES:
            bad.append(f"module {name}: {n_lines} lines")
        for qual, node in _functions(tree):
            length = node.end_lineno - node.lineno + 1
            if length > MAX_FUNCTION_LINES and f"{name}:{qual}" not in LONG_FUNCTIONS:
                bad.append(f"function {name}:{qual}: {length} lines")
    assert not bad, (
        f"over {MAX_FUNCTION_LINES} lines a function or {MAX_MODULE_LINES} a module:\n"
        + "\n".join(bad)
    )


def _enclosing_functions(tree: ast.AST):
    """(qualified function name or '<module>', raise node) for every raise."""
    for qual, node in _functions(tree):
        for child in ast.walk(node):
            if isinstance(child, ast.Raise):
                yield qual, child
    # Raises at module level (outside any function).
    inside = {id(r) for _, f in _functions(tree) for r in ast.walk(f) if isinstance(r, ast.Raise)}
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise) and id(node) not in inside:
            yield "<module>", node


def test_no_bare_value_or_runtime_errors():
    bad = []
    for name, tree in TREES.items():
        for qual, node in _enclosing_functions(tree):
            exc = node.exc
            if isinstance(exc, ast.Call):
                exc = exc.func
            if isinstance(exc, ast.Name) and exc.id in ("ValueError", "RuntimeError"):
                key = f"{name}:{qual}"
                if key not in PROGRAMMER_ERROR_CHECKS:
                    where = f"{MODULES[name].relative_to(ROOT)}:{node.lineno}"
                    bad.append(f"{where} {key} raises {exc.id}")
    assert not bad, "bare errors (raise a LolaError subclass, or list a programmer check):\n" + (
        "\n".join(bad)
    )


@pytest.mark.parametrize("package", LAYERS)
def test_every_package_is_a_layer(package):
    assert (ROOT / package / "__init__.py").exists()
