"""Resumable, parallel Monte Carlo sweeps: every finished trial is appended to a CSV at once.

A sweep is a list of trial specs (dicts with a unique ``trial_id``) and a worker function (importable, top level)
that maps a spec to a result dict. Results are written row by row by the parent process as they arrive, so an
interrupted sweep loses no finished trial; running the same sweep again skips every ``trial_id`` already in the
file with an empty ``error`` column (an errored trial runs again). A file whose header lacks one of the new rows'
columns (written by older code) is refused before any trial runs. Workers are separate processes ("spawn" start
method: each builds its own MuJoCo model).
"""

from __future__ import annotations

import csv
import multiprocessing as mp
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

from tqdm import tqdm

ID = "trial_id"
ERROR = "error"  # a result column: non-empty when the trial raised (the trial is run again on resume)


class ResumeError(ValueError):
    """An existing results CSV this sweep cannot append to: its header lacks some of the rows' columns."""


def read_rows(path: Path) -> list[dict[str, str]]:
    """All rows of a results CSV ([] if it does not exist). A torn last line (killed mid-write) is dropped."""
    path = Path(path)
    if not path.exists():
        return []
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return [r for r in rows if r.get(ID) and None not in r.values()]


def finished(rows: Iterable[dict]) -> list[dict]:
    """The rows whose trial is done: those without an error (an errored trial runs again on resume)."""
    return [r for r in rows if not r.get(ERROR)]


def check_resumable(out_csv: Path, specs: list[dict], columns: Sequence[str] = ()) -> None:
    """Before any trial runs: raise ResumeError if `out_csv` exists with a header that lacks a column the new rows
    will have (the specs' keys and the worker's result `columns`): appending them would fail mid-sweep."""
    path = Path(out_csv)
    if not path.exists():
        return
    with path.open(newline="") as f:
        header = next(csv.reader(f), [])
    missing = [c for c in [*(specs[0] if specs else {}), *columns] if header and c not in header]
    if missing:
        raise ResumeError(f"{path}: its header lacks the column(s) {', '.join(missing)} this sweep writes (written "
                          "by other code), so it cannot be resumed; use a new folder")


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def run_sweep(
    specs: Iterable[dict],
    worker: Callable[[dict], dict],
    out_csv: Path,
    workers: int | None = None,
    progress: bool = True,
    desc: str = "trials",
    columns: Sequence[str] = (),
) -> tuple[list[dict[str, str]], int]:
    """Run every spec not yet finished in `out_csv` through `worker`; return the file's rows of these specs
    afterwards (rows of other specs stay in the file) and how many of these specs were finished before.

    columns: the keys of the worker's result dicts, if known: a resumed file's header must hold them and the specs'
    keys (else ResumeError before any trial runs)."""
    out_csv = Path(out_csv)
    out_csv.parent.mkdir(parents=True, exist_ok=True)
    specs = list(specs)
    ids = [s[ID] for s in specs]
    if len(set(ids)) != len(ids):
        raise ValueError("trial ids in a sweep must be unique")
    check_resumable(out_csv, specs, columns)
    writer = _RowWriter(out_csv)
    done = {r[ID] for r in writer.kept}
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
    return [r for r in read_rows(out_csv) if r[ID] in wanted], len(specs) - len(todo)


class _RowWriter:
    """Appends dict rows to a CSV, writing the header once; the columns are fixed by the first row written."""

    def __init__(self, path: Path):
        self._path = path
        existing = read_rows(path)
        self._fields = list(existing[0].keys()) if existing else None
        self.kept = finished(existing)  # the rows already done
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
