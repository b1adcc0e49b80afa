"""The project's one exception hierarchy: every package's errors under `LolaError`."""

import ast
import importlib
import inspect
from pathlib import Path

import pytest

from scenes.exceptions import LolaError, SceneError
from scripts.exceptions import UsageError

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = {path.parent.name for path in ROOT.glob("*/__init__.py")}
EXCEPTION_MODULES = sorted(
    ".".join(path.relative_to(ROOT).with_suffix("").parts) for path in ROOT.glob("*/exceptions.py")
)


def test_every_package_with_errors_is_found():
    assert "scenes.exceptions" in EXCEPTION_MODULES and "scripts.exceptions" in EXCEPTION_MODULES


@pytest.mark.parametrize("module_name", EXCEPTION_MODULES)
def test_every_error_class_is_under_the_base(module_name):
    module = importlib.import_module(module_name)
    classes = [
        c for _, c in inspect.getmembers(module, inspect.isclass) if c.__module__ == module_name
    ]
    assert classes, f"{module_name} defines no error class"
    for cls in classes:
        assert issubclass(cls, LolaError), f"{cls.__qualname__} is not a LolaError"


@pytest.mark.parametrize("module_name", EXCEPTION_MODULES)
def test_exception_modules_import_only_the_base(module_name):
    """An exceptions module stays at the bottom of its package: it imports nothing of the
    project but the base error, so any module may import it without an import circle."""
    tree = ast.parse((ROOT / Path(*module_name.split("."))).with_suffix(".py").read_text())
    imported = {
        node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module
    } | {a.name for node in ast.walk(tree) if isinstance(node, ast.Import) for a in node.names}
    project = {m for m in imported if m.split(".")[0] in PACKAGES}
    assert project <= {"scenes.exceptions"}, project


def test_scene_and_usage_errors():
    assert issubclass(SceneError, ValueError)  # as scene errors were before the hierarchy
    assert issubclass(UsageError, LolaError)
    err = SceneError("must be > 0 m, got -0.1", "bar.toml", "obstacles[2].size")
    assert str(err) == "bar.toml: obstacles[2].size: must be > 0 m, got -0.1"
    assert isinstance(err, LolaError)
