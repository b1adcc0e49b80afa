"""`lola suite --grid KEY=V1,V2`: parameter grids over the `lola run` options.

Each ``--grid`` names one key and its values; the suite runs every scene in the cross
product of the modes, the grids' values (in the order given) and the seeds. A
*combination* is one mode with one value per grid key; its name, e.g.
``optimized,params=n7,budget=0.5`` (the mode alone without a grid), labels the rows of
suite.md, the episodes' folders and the per-episode files.

Keys (the `lola run` flag each one stands for):

- ``params``: ``n3`` or ``n7`` (``--params``);
- ``gradient``: ``fd`` or ``analytic`` (``--gradient``);
- ``budget``: planning budget per step in [s], positive numbers (``--budget``); not with
  ``--deterministic``, whose budgets are counted in integrations;
- ``stabilizer``: ``on`` or ``off`` (``--no-stabilizer``);
- ``avoidance``: ``on`` or ``off`` (``--no-avoidance``).

The optimiser on/off is the ``--modes`` axis (``heuristic``, ``optimized``), not a key.
``params`` and ``gradient`` shape only the optimiser's search, so the ``heuristic`` mode
(which executes the planner's parameters) is not crossed with them: it runs once per value
of the other keys, and its combination names leave them out. ``budget`` bounds the
planning of both modes and is crossed with both.

A number's name is its shortest form (``format(v, "g")``, e.g. ``budget=0.5``) when that
reads back as the same number, else Python's round-trip ``repr`` (``budget=0.1234567``), so
two values never share a name, a folder or an episode file.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from scripts.exceptions import UsageError

SWITCH = ("on", "off")
#: The grid keys and their valid values (None: a positive number).
KEYS: dict[str, tuple[str, ...] | None] = {
    "params": ("n3", "n7"),
    "gradient": ("fd", "analytic"),
    "budget": None,
    "stabilizer": SWITCH,
    "avoidance": SWITCH,
}

#: The keys that only the ``optimized`` mode is crossed with (module docstring).
OPTIMIZER_ONLY = ("params", "gradient")

#: One combination's grid values: ``(("params", "n7"), ("budget", 0.5))``.
GridValues = tuple[tuple[str, str | float], ...]


def _value(key: str, text: str) -> str | float:
    valid = KEYS[key]
    if valid is not None:
        if text not in valid:
            raise UsageError(
                f"--grid {key}: unknown value {text!r}; valid values: {', '.join(valid)}"
            )
        return text
    try:
        number = float(text)
    except ValueError:
        number = math.nan
    if not (number > 0 and math.isfinite(number)):
        raise UsageError(
            f"--grid {key}: expected positive numbers of seconds (e.g. budget=0.2,0.5), "
            f"got {text!r}"
        )
    return number


def parse_grid(items: Sequence[str], deterministic: bool) -> dict[str, tuple[str | float, ...]]:
    """``["params=n3,n7", "budget=0.2"]`` -> ``{"params": ("n3", "n7"), "budget": (0.2,)}``.

    Raises:
        UsageError: no ``=``, an unknown key, a key given twice, no or a bad value, a value
            given twice, ``budget`` with ``deterministic``.
    """
    grid: dict[str, tuple[str | float, ...]] = {}
    for item in items:
        key, sep, values = (part.strip() for part in item.partition("="))
        if not sep:
            raise UsageError(f"--grid {item!r}: expected KEY=V1,V2 (e.g. params=n3,n7)")
        if key not in KEYS:
            raise UsageError(f"--grid: unknown key {key!r}; valid keys: {', '.join(KEYS)}")
        if key in grid:
            raise UsageError(f"--grid {key} is given twice; give its values once: {key}=V1,V2")
        texts = [v.strip() for v in values.split(",") if v.strip()]
        if not texts:
            raise UsageError(f"--grid {key}: no values; expected {key}=V1,V2")
        parsed = tuple(_value(key, t) for t in texts)
        if len(set(parsed)) != len(parsed):
            raise UsageError(f"--grid {key}: a value is given twice in {values!r}")
        grid[key] = parsed
    if deterministic and "budget" in grid:
        raise UsageError(
            "--grid budget does not go with --deterministic (its budgets are counted in "
            "integrations, not seconds); drop one of them"
        )
    return grid


def combinations(
    grid: dict[str, tuple[str | float, ...]], mode: str = "optimized"
) -> list[GridValues]:
    """The cross product of the grid's values for `mode`, the first key slowest; ``[()]``
    without one. The ``heuristic`` mode leaves out the keys of `OPTIMIZER_ONLY`."""
    out: list[GridValues] = [()]
    for key, values in grid.items():
        if mode == "heuristic" and key in OPTIMIZER_ONLY:
            continue
        out = [(*c, (key, v)) for c in out for v in values]
    return out


def _text(value: str | float) -> str:
    """The value's name: shortest when exact, else round-trip (module docstring)."""
    if not isinstance(value, float):
        return value
    short = format(value, "g")
    return short if float(short) == value else repr(value)


def combination_name(mode: str, values: GridValues) -> str:
    """``optimized,params=n7,budget=0.5``; the mode alone without grid values."""
    return ",".join([mode, *(f"{k}={_text(v)}" for k, v in values)])


def optimizer_fields(values: GridValues) -> dict:
    """The `StepOptimizerConfig` fields that the grid values set."""
    v = dict(values)
    out: dict = {}
    if "params" in v:
        out["parameterization"] = v["params"]
    if "gradient" in v:
        out["gradient"] = v["gradient"]
    if "budget" in v:
        out["budget_s"] = float(v["budget"])
    return out


def episode_fields(values: GridValues) -> dict:
    """The `EpisodeOptions` fields that the grid values set."""
    v = dict(values)
    return {name: v[name] == "on" for name in ("stabilizer", "avoidance") if name in v}
