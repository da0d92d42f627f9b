"""Reading a rerun .rrd back in tests (library-notes.md section 6: rerun's RrdReader, 0.41-0.47, after the footer)."""

from __future__ import annotations

from pathlib import Path

from rerun.chunk import RrdReader


def entities(path: str | Path) -> dict[str, list]:
    """entity path -> its chunks."""
    chunks: dict[str, list] = {}
    for c in RrdReader(str(path)).stream().to_chunks():
        chunks.setdefault(c.entity_path, []).append(c)
    return chunks


def temporal(chunks: dict[str, list], path: str, column: str) -> tuple[list[float], list]:
    """(sim_time s, values of `column`) of an entity's per-tick (non-static) rows, in the order written."""
    batches = [c.to_record_batch() for c in chunks[path] if not c.is_static]
    times = [t.total_seconds() for b in batches for t in b.column("sim_time").to_pylist()]
    return times, [v for b in batches for v in b.column(column).to_pylist()]


def times(chunks: dict[str, list], path: str) -> list[float]:
    """sim_time (s) of an entity's per-tick rows."""
    return temporal(chunks, path, "sim_time")[0]
