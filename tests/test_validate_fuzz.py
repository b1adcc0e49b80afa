"""A property-based fuzz test of `lola validate` (issue 15): every mutated scene ends cleanly.

The cases start from the shipped scenes (`scenes/*.toml`, the mesh folder beside them) and
mutate them with hypothesis: in the parsed TOML, a value replaced by another type (string,
integer, float, array, boolean, table, date), by an out-of-range number (negative, zero,
huge, tiny, nan, inf), a number scaled or shifted in place, a string replaced (names,
shapes, feet, files: '/', 'world', '..', control characters), a key dropped or added (a
known key in the wrong place or an unknown one), a value wrapped in an array or a table or
unwrapped; or in the raw text, bytes inserted, deleted, flipped, duplicated or cut off,
invalid UTF-8 and NUL bytes among them.

Every case: `lola validate` (the CLI's `main`, in this process, with stdout, stderr, the
file descriptors 1 and 2 and warnings captured) exits 0 with the line ``ok  NAME (PATH)``,
or 2 with the one line ``bad PATH: problem``; any exception escaping, a warning or a second
line fails. Its verdict must equal whether `lola run SCENE --time-limit 0.01` (heuristic,
deterministic, quiet; outputs/<name>/ in a temporary working folder) starts, i.e. does not
exit 2, checked where it is affordable: every case validate calls bad is run too (it fails
as fast, at the same check: run's one line must end with validate's problem); of the cases
it calls ok, a fixed sample (crc32 of the file, one in `OK_RUN_EVERY`) and, in the second
test, `LOLA_FUZZ_RUNS` ok cases of numbers and strings changed in place (the values a run
meets first) must start (exit 0, no traceback). The `@example`s are the bugs this found.

Default: 1000 cases and 30 ok runs, derandomised (the same cases on every machine), about
80 s on 2 cores. The longer run, with fresh random cases each time (setting
`LOLA_FUZZ_EXAMPLES` at all switches derandomisation off; a failure prints the
`@reproduce_failure` to replay it):

    LOLA_FUZZ_EXAMPLES=20000 LOLA_FUZZ_RUNS=300 python3 -m pytest -q tests/test_validate_fuzz.py

(5000 cases and 150 ok runs took 6 minutes.)
"""

from __future__ import annotations

import contextlib
import datetime
import io
import math
import os
import shutil
import sys
import tempfile
import tomllib
import warnings
import zlib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, event, example, given, settings
from hypothesis import strategies as st
from hypothesis.configuration import set_hypothesis_home_dir
from scene_texts import FLAT

from scenes import list_scenes, scenes_dir
from scenes.parser import (
    COMMAND_KEYS,
    FOOTSTEP_KEYS,
    GOAL_KEYS,
    MODEL_ERROR_KEYS,
    OBSTACLE_COMMON_KEYS,
    PUSH_KEYS,
    SHAPE_KEYS,
    TOP_LEVEL_KEYS,
)
from scripts import cli

#: hypothesis's caches (and a failure's patch) in a temporary folder, not .hypothesis/ here
set_hypothesis_home_dir(tempfile.mkdtemp(prefix="lola-fuzz-hypothesis-"))
EXAMPLES = int(os.environ.get("LOLA_FUZZ_EXAMPLES", "1000"))
RUNS = int(os.environ.get("LOLA_FUZZ_RUNS", "30"))
#: Derandomised unless a longer run asks for more cases than the default.
DERANDOMIZE = "LOLA_FUZZ_EXAMPLES" not in os.environ
RUN_ARGS = ["--time-limit", "0.01", "--no-optimize", "--deterministic", "--quiet"]

SCENES = {p.name: p.read_bytes() for p in list_scenes()}
KNOWN_KEYS = sorted(
    set(TOP_LEVEL_KEYS)
    | set(GOAL_KEYS)
    | set(OBSTACLE_COMMON_KEYS)
    | {k for keys in SHAPE_KEYS.values() for k in keys}
    | {"velocity", "step_time", "upper_body_mass_scale"}
    | set(FOOTSTEP_KEYS)
    | set(PUSH_KEYS)
    | set(COMMAND_KEYS)
    | set(MODEL_ERROR_KEYS)
)
KNOWN_STRINGS = [
    "", " ", "box", "cylinder", "sphere", "capsule", "mesh", "torus", "left", "right",
    "reached", "unreachable", "floor", "torso", "lola/torso", "obstacle_0",
    "meshes/rock.stl", "meshes", "scene.toml", "../rock.stl", "/etc/passwd", "a\nb", "\x7f",
    "é", "\U0001f600", "world", "a/b", "..", ".", "/tmp/x", "outputs",
]  # fmt: skip
EXTREME_NUMBERS = [
    0, -1, 0.0, -0.0, 1e-300, -1e-9, 5e-324, 1e9, -1e9, 1e300, -1e300, 1.7976931348623157e308,
    math.nan, math.inf, -math.inf, 2**63 - 1, -(2**63), 10**30,
]  # fmt: skip


# ---------------------------------------------------------------------------------------
# TOML text of a (mutated) scene dict: every table inline, so any nesting can be written.


def _toml_string(text: str) -> str:
    out = []
    for c in text:
        if c in '"\\':
            out.append("\\" + c)
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def _toml_key(key: str) -> str:
    bare = key and all(c.isascii() and (c.isalnum() or c in "-_") for c in key)
    return key if bare else _toml_string(key)


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, datetime.date | datetime.time):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        items = (f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items())
        return "{" + ", ".join(items) + "}"
    raise TypeError(f"no TOML for {type(value).__name__}")


def to_toml(data: dict) -> bytes:
    return "".join(f"{_toml_key(k)} = {_toml_value(v)}\n" for k, v in data.items()).encode()


# ---------------------------------------------------------------------------------------
# Mutations.

scalars = st.one_of(
    st.booleans(),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(EXTREME_NUMBERS),
    st.text(max_size=12),
    st.sampled_from(KNOWN_STRINGS),
    st.sampled_from(
        [datetime.date(2024, 1, 1), datetime.time(12, 30), datetime.datetime(2024, 1, 1, 12)]
    ),
)
keys = st.sampled_from(KNOWN_KEYS) | st.text(max_size=8)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(keys, inner, max_size=3),
    max_leaves=6,
)


def _slots(node, path=()):
    """Every (container path, key or index) in the tree below `node`."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        yield path, k
        if isinstance(v, dict | list):
            yield from _slots(v, (*path, k))


def _containers(node, path=()):
    yield path
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        if isinstance(v, dict | list):
            yield from _containers(v, (*path, k))


def _at(data, path):
    for k in path:
        data = data[k]
    return data


def _number_change(draw, value):
    """A number scaled or shifted in place (mostly still valid: what a run meets first)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return draw(values)
    factor = draw(st.sampled_from([-1.0, 0.0, 0.5, 0.9, 1.1, 2.0, 10.0, 100.0, 1e3, 1e6]))
    shift = draw(st.floats(-3.0, 3.0))
    changed = value * factor + shift if draw(st.booleans()) else value * factor
    return int(changed) if isinstance(value, int) and draw(st.booleans()) else changed


strings = st.text(max_size=12) | st.sampled_from(KNOWN_STRINGS)


@st.composite
def mutated_data(draw, ops=("replace", "drop", "add", "wrap", "unwrap", "number", "string")):
    """A shipped scene's dict after 1-3 mutations, written as TOML."""
    name = draw(st.sampled_from(sorted(SCENES)))
    data = tomllib.loads(SCENES[name].decode())
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(ops))
        slots = list(_slots(data))
        if op == "add" or not slots:
            parent = _at(data, draw(st.sampled_from(list(_containers(data)))))
            if slots and draw(st.booleans()):  # a copy of another part of the scene
                p, k = draw(st.sampled_from(slots))
                new = _copy(_at(data, p)[k])
            else:
                new = draw(values)
            if isinstance(parent, dict):
                parent[draw(keys)] = new
            else:
                parent.insert(draw(st.integers(0, len(parent))), new)
            continue
        if op in ("string", "number"):  # the slots of that type, if there are any
            kind = str if op == "string" else (int, float)
            typed = [(p, k) for p, k in slots if _is(_at(data, p)[k], kind)]
            slots = typed or slots
        path, key = draw(st.sampled_from(slots))
        parent = _at(data, path)
        old = parent[key]
        if op == "drop":
            del parent[key]
        elif op == "replace":
            parent[key] = draw(values)
        elif op == "wrap":
            parent[key] = [old] if draw(st.booleans()) else {draw(keys): old}
        elif op == "unwrap" and isinstance(old, dict | list) and old:
            inner = list(old.values()) if isinstance(old, dict) else old
            parent[key] = draw(st.sampled_from(inner))
        elif op == "number":
            parent[key] = _number_change(draw, old)
        elif op == "string":
            parent[key] = draw(strings)
    return name, to_toml(data)


def _is(value, kind) -> bool:
    return isinstance(value, kind) and not isinstance(value, bool)


def _copy(value):
    if isinstance(value, dict):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value


SPECIAL_BYTES = [
    b"\xff", b"\xc0\x80", b"\xed\xa0\x80", b"\xc3", b"\x00", b"\r", b"\n", b"\n[", b'"', b"=",
    b"[[", b"]]", b"\xef\xbb\xbf", b"#", b"nan", b"-", b"1e400", b"'", b"{", b",",
]  # fmt: skip


@st.composite
def mutated_bytes(draw):
    """A shipped scene's file (comments and all) after 1-4 byte mutations."""
    name = draw(st.sampled_from(sorted(SCENES)))
    raw = bytearray(SCENES[name])
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["flip", "insert", "special", "delete", "duplicate", "cut"]))
        i = draw(st.integers(0, max(len(raw) - 1, 0)))
        if op == "flip" and raw:
            raw[i] ^= 1 << draw(st.integers(0, 7))
        elif op == "insert":
            raw[i:i] = draw(st.binary(min_size=1, max_size=8))
        elif op == "special":
            raw[i:i] = draw(st.sampled_from(SPECIAL_BYTES))
        elif op == "delete":
            del raw[i : i + draw(st.integers(1, 20))]
        elif op == "duplicate":
            j = i + draw(st.integers(1, 80))
            raw[j:j] = raw[i:j]
        elif op == "cut":
            del raw[i:]
    return name, bytes(raw)


cases = st.one_of(mutated_data(), mutated_bytes())


# ---------------------------------------------------------------------------------------
# The CLI in this process.


def lola(argv: list[str]) -> tuple[int, str]:
    """`lola ARGV` through `cli.main` in this process: (exit code, everything written to
    stdout and stderr, the file descriptors 1 and 2 included, and any warning as the
    interpreter would print it); any exception but SystemExit escapes."""
    captured = io.StringIO()
    with tempfile.TemporaryFile() as fd_out, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(fd_out.fileno(), 1)
        os.dup2(fd_out.fileno(), 2)
        try:
            with contextlib.redirect_stdout(captured), contextlib.redirect_stderr(captured):
                try:
                    code = cli.main(argv)
                except SystemExit as exit_:
                    code = exit_.code if isinstance(exit_.code, int) else 2
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        fd_out.seek(0)
        text = captured.getvalue() + fd_out.read().decode(errors="replace")
    text += "".join(
        warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught
    )
    return code, text


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """A folder with the shipped mesh files, where each case writes `scene.toml`; the
    working folder meanwhile, so that run's default output folder (outputs/<name>/) is
    inside it."""
    path = tmp_path_factory.mktemp("fuzz")
    shutil.copytree(scenes_dir() / "meshes", path / "meshes")
    cwd = Path.cwd()
    os.chdir(path)
    yield path
    os.chdir(cwd)


def _write(folder: Path, raw: bytes) -> Path:
    path = folder / "scene.toml"
    path.write_bytes(raw)
    return path


def _validate(path: Path) -> tuple[int, str]:
    """validate's exit code and its one line, after checking the line's form."""
    code, text = lola(["validate", str(path)])
    lines = text.splitlines()
    assert code in (0, 2) and len(lines) == 1, (code, text)
    form = "ok  " if code == 0 else f"bad {path}: "
    assert lines[0].startswith(form) and len(lines[0]) > len(form), lines[0]
    if code == 0:
        assert lines[0].endswith(f"({path})"), lines[0]
    return code, lines[0]


def _run(path: Path) -> tuple[int, str]:
    """`lola run SCENE --time-limit 0.01` (heuristic, deterministic, quiet): exit code and
    output; outputs/<name>/ lands in the working folder (`folder`)."""
    code, text = lola(["run", str(path), *RUN_ARGS])
    assert "Traceback" not in text, text
    return code, text


def _same_verdict(path: Path, code: int, line: str) -> None:
    """run starts (exit 0) where validate says ok; where it says bad, run exits 2 with the
    one line of the same problem."""
    run_code, run_text = _run(path)
    if code == 0:
        assert run_code == 0, (line, run_text)
        return
    run_lines = run_text.splitlines()
    assert run_code == 2 and len(run_lines) == 1, (line, run_text)
    problem = line.removeprefix(f"bad {path}: ")
    assert run_lines[0].startswith("lola: error: ") and run_lines[0].endswith(problem), (
        line,
        run_text,
    )


FUZZ = settings(
    max_examples=EXAMPLES,
    derandomize=DERANDOMIZE,
    database=None,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
#: Of the cases validate calls ok, the contract test runs those whose crc32 this divides
#: (a fixed sample: about one in five); the run test below runs ok cases only.
OK_RUN_EVERY = 5


def _toml(text: str) -> tuple[str, bytes]:
    return "example", text.encode()


BOX = '[[obstacles]]\nname = "{name}"\nshape = "box"\nsize = [0.1, 1, 0.1]\npos = {pos}\n'


# Regressions: each was a traceback in lola run and lola validate, or validate's ok where
# run failed, before the fix named.
@FUZZ
@example(_toml(FLAT + BOX.format(name="a/b", pos="[2, 0, 0.05]")))  # dm_control's '/'
@example(_toml(FLAT + BOX.format(name="world", pos="[2, 0, 0.05]")))  # MuJoCo's world body
@example(_toml('name = "a\\u0000b"' + FLAT))  # mkdir of outputs/<name> before the check
@example(_toml(FLAT.replace("[4.0", "[1e300")))  # the floor grid overflowed
@example(_toml(FLAT + '[[footsteps]]\nfoot = "left"\npose = [1e300, 0.1, 0]\n'))
@example(_toml(FLAT + BOX.format(name="far", pos="[999, 999, 0]")))  # a 75 GB A* map
@example(_toml(FLAT + '"\\r" = 1\n'))  # run's line broke at the raw key
@given(case=cases)
def test_validate_answers_every_mutated_scene_with_one_line(folder, case):
    """ok and exit 0, or one line and exit 2; a bad verdict is run's too, the same
    problem; a fixed sample of the ok verdicts starts in run."""
    _, raw = case
    path = _write(folder, raw)
    code, line = _validate(path)
    event("validate: ok" if code == 0 else "validate: bad")
    if code == 2 or zlib.crc32(raw) % OK_RUN_EVERY == 0:
        event("run: ok case" if code == 0 else "run: bad case")
        _same_verdict(path, code, line)


@settings(FUZZ, max_examples=RUNS, suppress_health_check=list(HealthCheck))
@example(_toml(FLAT.replace("[0.0, 0.0, 0.0]", "[-1000, -1000, -1e300]")))  # Pose2D's range
@given(case=mutated_data(ops=("number", "number", "string", "drop", "add")))
def test_validate_ok_means_run_starts(folder, case):
    """A scene validate calls ok starts: `lola run SCENE --time-limit 0.01` exits 0 (cases
    mostly of numbers changed in place, the values a run meets first)."""
    _, raw = case
    path = _write(folder, raw)
    code, line = _validate(path)
    assume(code == 0)
    _same_verdict(path, code, line)
