"""Resumable, parallel Monte Carlo sweeps: every finished trial is appended to a CSV at once.

A sweep is a list of trial specs (dicts with a unique ``trial_id``) and a worker function (importable, top level)
that maps a spec to a result dict. Results are written row by row by the parent process as they arrive, so an
interrupted sweep loses no finished trial; running the same sweep again skips every ``trial_id`` already in the
file. Workers are separate processes ("spawn" start method: each builds its own MuJoCo model).
"""

from __future__ import annotations

import csv
import multiprocessing as mp
import os
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

from tqdm import tqdm

ID = "trial_id"


def read_rows(path: Path) -> list[dict[str, str]]:
    """All rows of a results CSV ([] if it does not exist). A torn last line (killed mid-write) is dropped."""
    path = Path(path)
    if not path.exists():
        return []
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return [r for r in rows if r.get(ID) and None not in r.values()]


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def run_sweep(
    specs: Iterable[dict],
    worker: Callable[[dict], dict],
    out_csv: Path,
    workers: int | None = None,
    progress: bool = True,
    desc: str = "trials",
) -> list[dict[str, str]]:
    """Run every spec not yet in `out_csv` through `worker`; return the file's rows of these specs afterwards (rows
    of other specs stay in the file)."""
    out_csv = Path(out_csv)
    out_csv.parent.mkdir(parents=True, exist_ok=True)
    specs = list(specs)
    ids = [s[ID] for s in specs]
    if len(set(ids)) != len(ids):
        raise ValueError("trial ids in a sweep must be unique")
    writer = _RowWriter(out_csv)
    done = {r[ID] for r in writer.kept}  # an errored trial is run again
    todo = [s for s in specs if s[ID] not in done]
    workers = default_workers() if workers is None else int(workers)
    bar = tqdm(total=len(specs), initial=len(specs) - len(todo), desc=desc, unit="trial", disable=not progress)
    try:
        if workers <= 1:
            for spec in todo:
                writer.write({**spec, **worker(spec)})
                bar.update()
        else:
            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
                pending = {pool.submit(worker, s): s for s in todo[: 4 * workers]}
                queue = iter(todo[4 * workers :])
                while pending:
                    finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        spec = pending.pop(fut)
                        writer.write({**spec, **fut.result()})
                        bar.update()
                        nxt = next(queue, None)
                        if nxt is not None:
                            pending[pool.submit(worker, nxt)] = nxt
    finally:
        writer.close()
        bar.close()
    wanted = set(ids)
    return [r for r in read_rows(out_csv) if r[ID] in wanted]


class _RowWriter:
    """Appends dict rows to a CSV, writing the header once; the columns are fixed by the first row written."""

    def __init__(self, path: Path):
        self._path = path
        existing = read_rows(path)
        self._fields = list(existing[0].keys()) if existing else None
        self.kept = [r for r in existing if not r.get("error")]  # the rows already done
        if existing:  # drops a torn last line, and errored rows (their trials run again), before appending
            _rewrite(path, self.kept, self._fields)
        self._file = None
        self._writer = None

    def write(self, row: dict) -> None:
        if self._writer is None:
            new = self._fields is None
            self._fields = self._fields or list(row.keys())
            self._file = self._path.open("a", newline="")
            self._writer = csv.DictWriter(self._file, fieldnames=self._fields, extrasaction="raise")
            if new:
                self._writer.writeheader()
        missing = set(self._fields) - set(row)
        if missing:
            raise ValueError(f"result row lacks columns {sorted(missing)}")
        self._writer.writerow(row)
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        if self._file is not None:
            self._file.close()


def _rewrite(path: Path, rows: list[dict], fields: list[str]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)
