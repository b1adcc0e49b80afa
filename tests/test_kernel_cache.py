"""scripts.kernel_cache: a kernel module without numba's index files counts as uncompiled
(the CLI then says that the run compiles them)."""

from __future__ import annotations

import sys

from scripts import kernel_cache


def test_modules_without_an_index_are_uncompiled(tmp_path, monkeypatch):
    for name in ("compiled_mod", "plain_mod"):
        (tmp_path / f"{name}.py").write_text("x = 1\n")
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "__pycache__" / "compiled_mod.kernel-3.py311.nbi").write_bytes(b"")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(kernel_cache, "KERNEL_MODULES", ("compiled_mod", "plain_mod", "gone"))
    assert kernel_cache.uncompiled_modules() == ["plain_mod", "gone"]
    for name in ("compiled_mod", "plain_mod"):
        sys.modules.pop(name, None)


def test_the_list_names_every_module_with_kernels():
    """Every project module that imports numba is in KERNEL_MODULES."""
    import pathlib

    root = pathlib.Path(kernel_cache.__file__).resolve().parents[1]
    found = set()
    for package in ("optimizer", "planner", "robot", "sim", "scenes", "scripts"):
        for path in (root / package).glob("*.py"):
            text = path.read_text()
            if "from numba import" in text or "import numba" in text:
                found.add(f"{package}.{path.stem}")
    assert found == set(kernel_cache.KERNEL_MODULES)
