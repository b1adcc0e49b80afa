"""Reading a recording back: what an `.rrd` file holds per entity.

`rerun.chunk.RrdReader(path).store().stream()` yields the chunks (each with `entity_path`
(with a leading '/'), `num_rows`, `is_static`, `timeline_names`, `to_record_batch()`, whose
columns are named like `Scalars:scalars` and `sim_time`); `read_entities` sums them per
entity, `read_rows` gives one entity's rows as columns. The file is complete only after
`EpisodeRecorder.close`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import rerun as rr


@dataclass
class EntityRows:
    """What an `.rrd` file holds for one entity path (summed over its chunks)."""

    rows: int = 0
    static: bool = False
    timelines: set[str] = field(default_factory=set)
    components: set[str] = field(default_factory=set)


def read_entities(path: Path) -> dict[str, EntityRows]:
    """Entity paths of a recording (without the leading '/') and what each holds.

    Reads the first recording store of the file with `rerun.chunk.RrdReader`.
    """
    store = rr.chunk.RrdReader(Path(path)).store()
    out: dict[str, EntityRows] = {}
    for chunk in store.stream():
        entry = out.setdefault(chunk.entity_path.lstrip("/"), EntityRows())
        entry.rows += chunk.num_rows
        entry.static |= chunk.is_static
        entry.timelines |= set(chunk.timeline_names)
        names = chunk.to_record_batch().schema.names
        entry.components |= {n for n in names if ":" in n}
    return out


def read_rows(path: Path, entity: str, *, static: bool = False) -> dict[str, list]:
    """The rows of one entity (without the leading '/'), column name -> values in row order
    (chunks in file order); only its static rows when `static`, else only the temporal ones.
    """
    out: dict[str, list] = {}
    for chunk in rr.chunk.RrdReader(Path(path)).store().stream():
        if chunk.entity_path.lstrip("/") != entity or chunk.is_static != static:
            continue
        for name, values in chunk.to_record_batch().to_pydict().items():
            out.setdefault(name, []).extend(values)
    return out
