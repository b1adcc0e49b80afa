"""One episode of `lola suite`: the job, its run, and its file ``DIR/episodes/*.json``.

Every finished episode is written at once into
``DIR/episodes/<scene>__<combination>__<seed>.json`` by the process that drives the suite
(so under Ray, on the machine that ran ``lola suite``, whichever node ran the episode):

- ``key``: what `--resume` matches exactly: the episode's ``options`` (mode, seed, grid
  values, deterministic, time limit, record), the scene file's SHA-256 (``scene_sha256``),
  those of the mesh files it names (``mesh_sha256``) and the project's commit (``<sha>``,
  ``<sha>+dirty.<digest>`` when the checkout differs from it, the digest covering the
  diff and the untracked files; ``unknown`` outside a git checkout);
- ``record``: the record of :func:`scripts.suite.aggregate` (``summary``: the episode's
  summary.json, or ``error``: one line).

A file is written to a temporary name and renamed, so it is whole or absent.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from scripts.exceptions import UsageError
from scripts.suite_grid import GridValues, combination_name, episode_fields, optimizer_fields

MODES = ("heuristic", "optimized")
ROOT = Path(__file__).resolve().parent.parent
EPISODES = "episodes"
#: One BLAS/OpenMP thread per worker: the episodes are the parallelism.
WORKER_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}


@dataclass(frozen=True)
class EpisodeJob:
    """One episode of the suite (picklable, for the worker processes and Ray tasks).

    Attributes:
        scene: The scene's name (the row's label and the output folder's name).
        scene_path: The scene file.
        mode: One of :data:`MODES`.
        seed: The sensor-noise seed (the scene's own when ``--seeds`` is not given).
        out_dir: Where the episode writes summary.json.
        deterministic: Budgets in integrations/expansions, not wall time.
        record: Write recording.rrd.
        time_limit_s: Sim-time limit [s]; None: from the distance to the goal.
        grid: The combination's grid values (`scripts.suite_grid`).
    """

    scene: str
    scene_path: str
    mode: str
    seed: int
    out_dir: str
    deterministic: bool = False
    record: bool = False
    time_limit_s: float | None = None
    grid: GridValues = field(default=())

    @property
    def combination(self) -> str:
        return combination_name(self.mode, self.grid)

    @property
    def name(self) -> str:
        """``<scene>__<combination>__<seed>``: the episode file's stem."""
        return f"{self.scene}__{self.combination}__{self.seed}"

    def options(self) -> dict:
        """The options that decide the episode's result (not where it is written)."""
        return {
            "mode": self.mode,
            "seed": self.seed,
            "grid": {k: v for k, v in self.grid},
            "deterministic": self.deterministic,
            "time_limit_s": self.time_limit_s,
            "record": self.record,
        }


def optimizer_config(mode: str, deterministic: bool, grid: GridValues = ()):
    """The `StepOptimizerConfig` of a mode and a combination's grid values."""
    from optimizer.step_optimizer import StepOptimizerConfig

    if mode not in MODES:
        raise UsageError(f"unknown mode {mode!r}; valid modes: {list(MODES)}")
    return StepOptimizerConfig(
        optimize=mode == "optimized", deterministic=deterministic, **optimizer_fields(grid)
    )


def one_line(err: BaseException) -> str:
    """An exception as one line: its type and the first line of its message."""
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__


def job_record(job: EpisodeJob, **fields) -> dict:
    """The record of :func:`scripts.suite.aggregate` for `job`, with `fields`."""
    return {
        "scene": job.scene,
        "mode": job.mode,
        "combination": job.combination,
        "grid": {k: v for k, v in job.grid},
        "seed": job.seed,
        "out_dir": job.out_dir,
        **fields,
    }


def run_job(job: EpisodeJob) -> dict:
    """Run one episode; its record (never raises for a bad episode)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        from dataclasses import replace

        from scenes import load_scene
        from sim.episode import EpisodeOptions, run_episode

        scene = replace(load_scene(job.scene_path), seed=job.seed)
        options = EpisodeOptions(
            out_dir=Path(job.out_dir),
            seed=job.seed,
            record=job.record,
            progress=False,
            time_limit_s=job.time_limit_s,
            optimizer=optimizer_config(job.mode, job.deterministic, job.grid),
            **episode_fields(job.grid),
        )
        return job_record(job, summary=run_episode(scene, options).summary)
    except Exception as err:  # a bad episode is a row, not the end of the suite
        return job_record(job, error=one_line(err))


# --------------------------------------------------------------------------------------
# The per-episode files


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


#: Untracked files that count towards the dirty digest: what decides an episode (code,
#: scenes, the robot model, meshes), not results or environments.
SOURCE_SUFFIXES = (".py", ".toml", ".xml", ".stl", ".obj", ".ply", ".off", ".glb", ".gltf")


def project_commit(root: Path = ROOT, exclude: Path | None = None) -> str:
    """``<sha>``, ``<sha>+dirty.<digest>`` or ``unknown`` (no git checkout).

    The digest (16 hex digits of a SHA-256) covers ``git diff HEAD`` and the path and bytes
    of every untracked file git does not ignore whose suffix is one of `SOURCE_SUFFIXES`,
    outside `exclude` (the suite's own output folder), so two different uncommitted states
    of the project never share a key (`--resume` would otherwise take one's episodes for
    the other's), and a suite's own files never change it."""

    def git(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["git", *args], cwd=root, capture_output=True, timeout=60)

    try:
        sha = git("rev-parse", "HEAD")
        if sha.returncode != 0:
            return "unknown"
        diff = git("diff", "HEAD", "--binary")
        untracked = git("ls-files", "--others", "--exclude-standard", "-z")
        if diff.returncode != 0 or untracked.returncode != 0:
            return "unknown"
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    skip = None if exclude is None else Path(exclude).resolve()
    names = []
    for raw in untracked.stdout.split(b"\0"):
        path = (root / os.fsdecode(raw)).resolve() if raw else None
        if path is None or path.suffix.lower() not in SOURCE_SUFFIXES:
            continue
        if skip is not None and path.is_relative_to(skip):
            continue
        names.append(raw)
    commit = sha.stdout.decode().strip()
    if not diff.stdout and not names:
        return commit
    digest = hashlib.sha256(diff.stdout)
    for raw in sorted(names):
        digest.update(b"\0" + raw + b"\0")
        try:
            digest.update((root / os.fsdecode(raw)).read_bytes())
        except OSError:  # vanished or unreadable: its name still counts
            pass
    return f"{commit}+dirty.{digest.hexdigest()[:16]}"


def scene_hashes(path: str | Path) -> dict:
    """The key's hashes of a scene: ``scene_sha256`` (the file) and ``mesh_sha256`` (every
    mesh file the scene names, by its path relative to the scene's folder, where meshes
    must lie, so that the key does not depend on where the checkout is; a change to a mesh
    is a change to the course). A scene that no longer loads keeps only its file's hash (it
    is an error row)."""
    from scenes import SceneError, load_scene

    hashes = {"scene_sha256": file_sha256(path), "mesh_sha256": {}}
    try:
        scene = load_scene(path)
    except SceneError:
        return hashes
    folder = Path(path).resolve().parent
    meshes = {Path(o.mesh_file) for o in scene.obstacles if o.mesh_file is not None}
    hashes["mesh_sha256"] = {
        m.relative_to(folder).as_posix(): file_sha256(m) for m in sorted(meshes)
    }
    return hashes


def episode_key(job: EpisodeJob, hashes: dict, commit: str) -> dict:
    """What `--resume` compares: the options, the scene's hashes (`scene_hashes`), the
    commit."""
    return {"options": job.options(), **hashes, "commit": commit}


def episode_path(out_dir: Path, job: EpisodeJob) -> Path:
    return Path(out_dir) / EPISODES / f"{job.name}.json"


def write_episode(out_dir: Path, job: EpisodeJob, key: dict, record: dict) -> Path:
    """Write the episode's file (whole or not at all); returns its path."""
    path = episode_path(out_dir, job)
    path.parent.mkdir(parents=True, exist_ok=True)
    content = {"episode": job.name, "scene_path": job.scene_path, "key": key, "record": record}
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(content, indent=2) + "\n")
    os.replace(tmp, path)
    return path


def finished_record(out_dir: Path, job: EpisodeJob, key: dict) -> dict | None:
    """The stored record of `job` when its file matches `key` exactly and holds a finished
    episode (a summary, not an error), else None."""
    path = episode_path(out_dir, job)
    try:
        stored = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(stored, dict) or stored.get("key") != key:
        return None
    record = stored.get("record")
    if not isinstance(record, dict) or "summary" not in record:
        return None
    return record
