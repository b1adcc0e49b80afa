"""Mesh files of mesh obstacles: read with trimesh, checked, cached."""

from __future__ import annotations

import functools
import pathlib

import numpy as np
import trimesh

from scenes.exceptions import SceneError


@functools.lru_cache(maxsize=64)
def _load_mesh_cached(
    path: pathlib.Path, mtime_ns: int, size: int
) -> tuple[np.ndarray, np.ndarray]:
    # mtime_ns and size are part of the cache key so an edited file is read again.
    del mtime_ns, size
    mesh = trimesh.load(path, force="mesh")
    if not isinstance(mesh, trimesh.Trimesh):
        raise SceneError(f"trimesh returned a {type(mesh).__name__}, not a Trimesh", str(path))
    if len(mesh.faces) == 0:
        raise SceneError(f"the mesh has no faces ({len(mesh.vertices)} vertices)", str(path))
    vertices = np.array(mesh.vertices, dtype=float)  # (n, 3)
    faces = np.array(mesh.faces, dtype=np.int64)  # (m, 3)
    if not np.all(np.isfinite(vertices)):
        raise SceneError("vertices are not all finite", str(path))
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return vertices, faces


def load_mesh(path: pathlib.Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(n, 3)`` in the file's units and faces ``(m, 3)`` of a mesh file, cached.

    The arrays are read-only because they are shared.

    Raises:
        SceneError: The file holds no mesh with faces, or its vertices are not finite (the
            message names the file).
        OSError, ValueError, ...: Whatever trimesh raises for a file it cannot parse.
    """
    stat = path.stat()
    return _load_mesh_cached(path, stat.st_mtime_ns, stat.st_size)
