"""Reading a rerun .rrd back in tests: sim3d.log's reader (read_entities, read_series; no pandas needed)."""

from __future__ import annotations

from sim3d.log import read_entities, read_series


def entities(path) -> dict[str, list]:  # noqa: ANN001
    """entity path -> its chunks."""
    return read_entities(path)


def temporal(chunks: dict[str, list], path: str, column: str) -> tuple[list[float], list]:
    """(sim_time s, values of `column`) of an entity's per-tick (non-static) rows, in the order written."""
    t, values = read_series(chunks, path, column)
    return t.tolist(), values


def times(chunks: dict[str, list], path: str) -> list[float]:
    """sim_time (s) of an entity's per-tick rows."""
    return read_series(chunks, path, None)[0].tolist()
