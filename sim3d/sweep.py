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
import io
import multiprocessing as mp
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from tqdm import tqdm

ID = "trial_id"
ERROR = "error"  # a result column: non-empty when the trial raised (the trial is run again on resume)


class ResumeError(ValueError):
    """An existing results CSV this sweep cannot use: unreadable, written by other code (its header lacks or adds
    columns), or being written by another sweep right now."""


def _read(path: Path) -> tuple[list[str] | None, list[dict[str, str]]]:
    """(header, rows) of a results CSV; (None, []) if it does not exist or has no complete header line. Only whole
    lines count (a line cut off by a kill mid-write is dropped), so do rows whose field count differs from the
    header's; a trial id written twice keeps its last row. ResumeError if the file cannot be read as text CSV."""
    path = Path(path)
    if not path.exists():
        return None, []
    try:
        with path.open(newline="") as f:  # newline="": the csv module's own line endings inside quoted fields
            text = f.read()
        reader = csv.DictReader(io.StringIO(text[: text.rfind("\n") + 1]))  # whole lines only
        header = reader.fieldnames
        if not header:
            return None, []
        rows: dict[str, dict[str, str]] = {}
        for r in reader:
            if r.get(ID) and None not in r and None not in r.values():
                rows[r[ID]] = r
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ResumeError(f"{path}: cannot be read as a results CSV ({err}); use a new folder") from None
    return header, list(rows.values())


def read_rows(path: Path) -> list[dict[str, str]]:
    """All rows of a results CSV ([] if it does not exist); see `_read` for what is dropped."""
    return _read(path)[1]


def finished(rows: Iterable[dict]) -> list[dict]:
    """The rows whose trial is done: those without an error (an errored trial runs again on resume)."""
    return [r for r in rows if not r.get(ERROR)]


def check_resumable(out_csv: Path, specs: list[dict], columns: Sequence[str] = ()) -> None:
    """Before any trial runs: raise ResumeError if `out_csv` exists and cannot be read, or its header differs from
    the columns the new rows will have (the specs' keys and the worker's result `columns`, when given): appending
    them would fail mid-sweep, or leave rows of two layouts in one file."""
    header, _ = _read(out_csv)
    if not header:
        return
    wanted = [*(specs[0] if specs else {}), *columns]
    missing = [c for c in wanted if c not in header]
    extra = [c for c in header if c not in wanted] if columns else []  # the rows' full set is known only then
    if missing or extra:
        parts = ([f"lacks the column(s) {', '.join(missing)} this sweep writes"] if missing else []) + \
                ([f"has the column(s) {', '.join(extra)} this sweep does not write"] if extra else [])
        what = " and ".join(parts)
        raise ResumeError(f"{out_csv}: its header {what} (written by other code), so it cannot be resumed; "
                          "use a new folder")


def _cores() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


MAX_WORKERS = 4 * _cores()  # each worker holds its own MuJoCo model and Python: more than this only costs memory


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
            _run_parallel(todo, worker, workers, writer, bar)
    except KeyboardInterrupt:
        raise SweepStopped(f"interrupted: {writer.count} trial(s) of this run saved in {out_csv}; run the same "
                           "command again to resume", status=130) from None
    finally:
        writer.close()
        bar.close()
    wanted = set(ids)
    return [r for r in read_rows(out_csv) if r[ID] in wanted], len(specs) - len(todo)


class SweepStopped(Exception):
    """The sweep stopped before its end (Ctrl-C, or a worker process died); every finished trial is in the file.
    `status`: the exit status a CLI should give (130 after Ctrl-C, 1 after a crash)."""

    def __init__(self, message: str, status: int):
        super().__init__(message)
        self.status = status


def _run_parallel(todo: list[dict], worker: Callable[[dict], dict], workers: int, writer: _RowWriter,
                  bar: tqdm) -> None:
    """The specs through a pool of `workers` spawned processes, at most 4 per worker queued. On Ctrl-C or a dead
    worker the results that have arrived are written, the queued trials cancelled (not waited for), and
    KeyboardInterrupt / SweepStopped raised."""
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"))
    pending: dict = {}
    try:
        pending = {pool.submit(worker, s): s for s in todo[: 4 * workers]}
        queue = iter(todo[4 * workers :])
        while pending:
            finished_now, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished_now:
                spec = pending.pop(fut)
                writer.write({**spec, **fut.result()})
                bar.update()
                nxt = next(queue, None)
                if nxt is not None:
                    pending[pool.submit(worker, nxt)] = nxt
    except (KeyboardInterrupt, BrokenProcessPool) as err:
        for fut, spec in pending.items():  # results that arrived meanwhile are kept
            if fut.done() and not fut.cancelled() and fut.exception() is None:
                writer.write({**spec, **fut.result()})
        pool.shutdown(wait=False, cancel_futures=True)
        if isinstance(err, KeyboardInterrupt):
            raise
        raise SweepStopped(f"a worker process died (a crash inside MuJoCo, or out of memory) with {len(pending)} "
                           f"trial(s) under way; {writer.count} trial(s) of this run are saved in {writer.path}; "
                           "run the same command again to resume", status=1) from None
    pool.shutdown(wait=True)


class _RowWriter:
    """Appends dict rows to a CSV under an exclusive lock (a second sweep on the same file is refused), writing the
    header once; the columns are the existing header's, else the first row's."""

    def __init__(self, path: Path):
        self._path = self.path = path
        self.count = 0  # rows written by this writer
        self._lock = _lock(path)
        header, existing = _read(path)
        self._fields = header
        self.kept = finished(existing)  # the rows already done
        if path.exists():  # the file from whole lines only: no torn line, no errored row (those trials run again)
            if header:
                _rewrite(path, self.kept, header)
            else:
                path.unlink()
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
        self.count += 1
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
        if self._lock is not None:
            self._lock.close()  # releases the lock


def _lock(path: Path):  # noqa: ANN202 (an open file, or None where fcntl does not exist)
    """An exclusive lock on `path`.lock for the sweep's lifetime; ResumeError if another process holds it."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        return None
    f = path.with_name(path.name + ".lock").open("w")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.close()
        raise ResumeError(f"{path}: another sweep is writing it now; wait for it, or use another folder") from None
    return f


def _rewrite(path: Path, rows: list[dict], fields: list[str]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)
