"""Resumable, parallel Monte Carlo sweeps: every finished trial is appended to a CSV at once.

A sweep is a list of trial specs (dicts with a unique ``trial_id``) and a worker function (importable, top level)
that maps a spec to a result dict. Results are written row by row by the parent process as they arrive, so an
interrupted sweep loses no finished trial; running the same sweep again skips every ``trial_id`` already in the
file with an empty ``error`` column (an errored trial runs again). A file whose header lacks one of the new rows'
columns or has one they do not write (other code), or that cannot be read, is refused before any trial runs; a
record cut off by a kill is dropped. The file is locked for the sweep (``trials.csv.lock``, left beside it; no lock
on Windows), so a second sweep on it is refused. A CLI claims the folder first (`claim_folder`: provenance.json,
the versions and commit that made its trials; a resume by others is refused unless asked). Ctrl-C, or a worker
process that dies, stops the sweep with what has arrived saved (SweepStopped: one line for a CLI, exit status
130 / 1). Workers are separate processes ("spawn" start method: each builds its own MuJoCo model; they ignore
Ctrl-C, which the parent handles).
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import json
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
    """(header, rows) of a results CSV; (None, []) if it does not exist or is empty. Every record is written with
    its line ending, so a file that does not end in one was cut off mid-write: its last record is dropped (a
    quoted field may hold line breaks, so this is decided on records, not lines). Rows whose field count differs
    from the header's are dropped too; a trial id written twice keeps its last row. ResumeError if the file cannot
    be read as text CSV, or has no complete header line."""
    path = Path(path)
    if not path.exists():
        return None, []
    try:
        with path.open(newline="") as f:  # newline="": the csv module's own line endings inside quoted fields
            text = f.read()
        if not text:
            return None, []
        records = list(csv.reader(io.StringIO(text)))
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ResumeError(f"{path}: cannot be read as a results CSV ({err}); use a new folder") from None
    if not text.endswith("\n"):
        records = records[:-1]  # the record being written when the sweep was killed
    if not records or not records[0]:
        raise ResumeError(f"{path}: no complete header line (cut off while it was written?); delete it or use a "
                          "new folder")
    header = records[0]
    rows: dict[str, dict[str, str]] = {}
    for rec in records[1:]:
        if len(rec) == len(header):
            r = dict(zip(header, rec, strict=True))
            if r.get(ID):
                rows[r[ID]] = r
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
    _check_header(out_csv, _read(out_csv)[0], specs, columns)


def _check_header(out_csv: Path, header: list[str] | None, specs: list[dict], columns: Sequence[str]) -> None:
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


PROVENANCE_PACKAGES = ("mujoco", "pinocchio", "numpy", "numba", "filterpy")  # what can move a trajectory
PROVENANCE_FILE = "provenance.json"  # beside a sweep's trials.csv: what made the folder's trials (claim_folder)


# what makes a number: the packages, the models and the install's pins (relative to the checkout)
CODE_PATHS = ("lipctl", "sim3d", "tools", "models", "pyproject.toml", "requirements-lock.txt")


def provenance(repo: Path | None = None) -> dict[str, str]:
    """What made a results folder's numbers: the versions of MuJoCo, Pinocchio, numpy, numba, filterpy and Python
    and the git commit of this checkout ('+ uncommitted changes' when its code differs from that commit: a changed
    or new file under CODE_PATHS; results, docs and tests are not the code that makes a number, so a sweep that
    rewrites a committed results folder is not marked; 'unknown' outside a git checkout). The one place every
    results folder, headline and --json output takes them from."""
    import platform
    import subprocess
    from importlib.metadata import PackageNotFoundError, version

    repo = repo or Path(__file__).resolve().parents[2]  # sim3d/experiments/sweep.py -> this checkout
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True,
                              timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", *CODE_PATHS], cwd=repo,
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        head, dirty = "", ""
    out = {}
    for name in PROVENANCE_PACKAGES:  # the installed distributions' versions (pinocchio's is 'pin')
        try:
            out[name] = version("pin" if name == "pinocchio" else name)
        except PackageNotFoundError:
            out[name] = _module_version(name)
    return {**out, "python": platform.python_version(),
            "git_commit": (head or "unknown") + (" + uncommitted changes" if head and dirty else "")}


def provenance_line(prov: dict[str, str]) -> str:
    """One printed line of a provenance(): the commit and the versions of MuJoCo, Pinocchio, numpy and Python."""
    return (f"commit {prov['git_commit']}; mujoco {prov['mujoco']}, pinocchio {prov['pinocchio']}, numpy "
            f"{prov['numpy']}, python {prov['python']}")


def _module_version(name: str) -> str:
    try:
        return str(__import__(name).__version__)
    except (ImportError, AttributeError):
        return "not installed"


def claim_folder(out_csv: Path, resume_any: bool = False, flag: str = "--resume-any", write: bool = True
                 ) -> dict[str, str]:
    """Before a sweep appends to `out_csv`: the folder's provenance.json must be this code's `provenance()`
    (versions and commit) when the folder already holds trials, else ResumeError (one line) unless `resume_any`.
    A folder with trials but without the file (older code) counts as 'unknown' and is refused the same way. A
    fresh folder gets the file; a resume with `resume_any` over a difference adds this run's provenance under
    'resumed_by'. With write False only the check (a tool's before any long run). Returns this run's provenance."""
    out_csv = Path(out_csv)
    now = provenance()
    path = out_csv.parent / PROVENANCE_FILE
    if not finished(read_rows(out_csv)):  # nothing to mix with: the folder is this run's
        if write:
            _write_json(path, now)
        return now
    try:
        made = json.loads(path.read_text())
        if not isinstance(made, dict):
            raise ValueError("not a JSON object")
    except FileNotFoundError:
        made = None
    except (OSError, ValueError) as err:
        raise ResumeError(f"{path}: cannot be read ({err}); use a new folder, or {flag} to resume anyway") from None
    if made is None:
        if not resume_any:
            raise ResumeError(f"{out_csv.parent}: its trials were made by unknown versions and commit (no "
                              f"{PROVENANCE_FILE}, older code); use a new folder, or {flag} to resume anyway")
        if write:
            _write_json(path, {**dict.fromkeys(now, "unknown"), "resumed_by": [now]})
        return now
    differ = [k for k in now if made.get(k) != now[k]]
    if differ:
        if not resume_any:
            what = ", ".join(f"{k} {made.get(k, 'unknown')} (now {now[k]})" for k in differ)
            raise ResumeError(f"{out_csv.parent}: its trials were made with {what}; use a new folder, or {flag} to "
                              "resume anyway")
        resumed = [r for r in made.get("resumed_by", []) if r != now] + [now]
        if write:
            _write_json(path, {**made, "resumed_by": resumed})
    return now


def _write_json(path: Path, obj: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n")
    tmp.replace(path)


def default_workers() -> int:
    """The cores this process may use."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


EXECUTORS = ("pool", "ray")
MAX_WORKERS = 4 * default_workers()  # each worker holds its own MuJoCo model and Python: more only costs memory


def run_sweep(
    specs: Iterable[dict],
    worker: Callable[[dict], dict],
    out_csv: Path,
    workers: int | None = None,
    progress: bool = True,
    desc: str = "trials",
    columns: Sequence[str] = (),
    executor: str = "pool",
    address: str | None = None,
) -> tuple[list[dict[str, str]], int]:
    """Run every spec not yet finished in `out_csv` through `worker`; return the file's rows of these specs
    afterwards (rows of other specs stay in the file) and how many of these specs were finished before.

    columns: the keys of the worker's result dicts, if known: a resumed file's header must hold them and the specs'
    keys (else ResumeError before any trial runs). executor: 'pool' (this machine's processes) or 'ray' (Ray tasks,
    `workers` of them in flight; address: a running cluster's, None for a local Ray of `workers` CPUs). The rows are
    the same whichever executor and worker count (each trial is its spec's alone; the order of the rows is the
    order they finished in)."""
    if executor not in EXECUTORS:
        raise ValueError(f"unknown executor {executor!r}; valid: {', '.join(EXECUTORS)}")
    out_csv = Path(out_csv)
    out_csv.parent.mkdir(parents=True, exist_ok=True)
    specs = list(specs)
    ids = [s[ID] for s in specs]
    if len(set(ids)) != len(ids):
        raise ValueError("trial ids in a sweep must be unique")
    writer = _RowWriter(out_csv, specs, columns)  # refuses a file it cannot resume (check_resumable's check)
    done = {r[ID] for r in writer.kept}
    todo = [s for s in specs if s[ID] not in done]
    workers = default_workers() if workers is None else int(workers)
    bar = tqdm(total=len(specs), initial=len(specs) - len(todo), desc=desc, unit="trial", disable=not progress)
    try:
        if executor == "ray":
            _run_ray(todo, worker, workers, writer, bar, address)
        elif workers <= 1:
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


def print_run_summary(rows: list[dict], resumed: int, wall_s: float, workers: int, out: Path) -> None:
    """The lines a sweep CLI prints at its end: trials run now and resumed, the wall time, and the errored trials
    (left out of every rate) with the first error."""
    print(f"{len(rows)} trials ({len(rows) - resumed} run now, {resumed} resumed) in {wall_s:.0f} s with {workers} "
          f"worker(s); outputs in {out}")
    errors = [r for r in rows if r.get(ERROR)]
    if errors:
        print(f"  {len(errors)} trial(s) raised an error and are left out of the rates (column '{ERROR}' of "
              f"trials.csv), e.g. {errors[0][ERROR]}")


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
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_ignore_sigint)
    pending: dict = {}  # submitted and not yet written
    try:
        for s in todo[: 4 * workers]:
            pending[pool.submit(worker, s)] = s
        queue = iter(todo[4 * workers :])
        while pending:
            finished_now, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished_now:
                writer.write({**pending[fut], **fut.result()})
                del pending[fut]
                bar.update()
                nxt = next(queue, None)
                if nxt is not None:
                    pending[pool.submit(worker, nxt)] = nxt
        pool.shutdown(wait=True)  # all done: the workers exit cleanly
    except (KeyboardInterrupt, BrokenProcessPool) as err:
        unfinished = 0
        for fut, spec in pending.items():  # results that arrived meanwhile are kept
            if fut.done() and not fut.cancelled() and fut.exception() is None:
                writer.write({**spec, **fut.result()})
            else:
                unfinished += 1
        if isinstance(err, KeyboardInterrupt):
            raise
        raise SweepStopped(f"a worker process died (a crash inside MuJoCo, or out of memory) with "
                           f"{unfinished} trial(s) running or queued; {writer.count} trial(s) of this run "
                           f"are saved in {writer.path}; run the same command again to resume", status=1) from None
    finally:  # stopped early: queued trials cancelled, running ones killed, nothing waited for
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in list((getattr(pool, "_processes", None) or {}).values()):  # no public way to stop them
            if proc.is_alive():
                proc.terminate()


RAY_TASK_RETRIES = 3  # a task whose Ray worker process died (node lost, killed) is run again up to this often


def ray_problem(address: str | None = None) -> str | None:
    """Why --executor ray cannot run here (ray not installed), or None."""
    import importlib.util

    if importlib.util.find_spec("ray") is None:
        return 'ray is not installed: pip install -e ".[ray]"'
    return None


@contextlib.contextmanager
def ray_session(address: str | None, workers: int):  # noqa: ANN201 (yields the ray module)
    """Ray for the duration of the block: the running one if this process already joined one, else a cluster joined
    at `address`, else a local Ray of `workers` CPUs; one started here is shut down at the end. ResumeError (one
    line) if it cannot be started or joined."""
    import ray

    started = not ray.is_initialized()
    if started:
        try:
            ray.init(address=address, num_cpus=None if address else workers, include_dashboard=False,
                     log_to_driver=False, configure_logging=False)
        except (ConnectionError, RuntimeError, ValueError) as err:
            raise ResumeError(f"--executor ray: cannot start or join Ray ({err})") from None
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def ray_map(fn: Callable, jobs: list[tuple], shared: object = None) -> list:
    """[fn(*job, shared) for job in jobs] as Ray tasks (one CPU each; inside a ray_session), in the jobs' order.
    `shared` (e.g. a large array every job reads) is put in Ray's object store once. A task whose worker process
    dies is re-run (RAY_TASK_RETRIES); one lost beyond that raises SweepStopped (status 1); Ctrl-C cancels the
    tasks in flight and raises KeyboardInterrupt."""
    import ray
    from ray.exceptions import RayError, RayTaskError

    task = ray.remote(num_cpus=1, max_retries=RAY_TASK_RETRIES, retry_exceptions=False)(fn)
    ref_shared = ray.put(shared)
    refs = [task.remote(*job, ref_shared) for job in jobs]
    try:
        return ray.get(refs)
    except BaseException as err:
        _cancel_in_flight(ray, refs)
        if isinstance(err, RayError) and not isinstance(err, RayTaskError):  # not fn raising (a bug): a lost worker
            raise SweepStopped(f"a Ray worker was lost {RAY_TASK_RETRIES + 1} times ({type(err).__name__})",
                               status=1) from None
        raise


def _run_ray(todo: list[dict], worker: Callable[[dict], dict], workers: int, writer: _RowWriter, bar: tqdm,
             address: str | None) -> None:
    """The specs as Ray tasks, `workers` in flight (one CPU each), results written as they arrive. A task whose worker
    process dies is re-run by Ray (RAY_TASK_RETRIES; a trial's result depends on its spec alone, so a re-run gives
    the same row); one lost beyond that stops the sweep (SweepStopped) with what has arrived saved. Ctrl-C cancels
    the tasks in flight. A Ray started here (no address, none running) is shut down at the end (ray_session)."""
    with ray_session(address, workers) as ray:
        _ray_tasks(todo, worker, workers, writer, bar, ray)


def _ray_tasks(todo: list[dict], worker: Callable[[dict], dict], workers: int, writer: _RowWriter, bar: tqdm,
               ray) -> None:  # noqa: ANN001 (the ray module)
    from ray.exceptions import RayError, RayTaskError

    task = ray.remote(num_cpus=1, max_retries=RAY_TASK_RETRIES, retry_exceptions=False)(worker)
    pending: dict = {}
    try:
        for s in todo[:workers]:  # a trial takes seconds, a task's round trip milliseconds: no queue needed
            pending[task.remote(s)] = s
        queue = iter(todo[workers:])
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                spec = pending.pop(ref)
                try:
                    writer.write({**spec, **ray.get(ref)})
                except RayTaskError:  # the worker function raised: a bug, not a lost worker
                    raise
                except RayError as err:  # its worker died more often than Ray retries
                    raise SweepStopped(f"a Ray worker was lost {RAY_TASK_RETRIES + 1} times running trial "
                                       f"{spec[ID]} ({type(err).__name__}); {writer.count} trial(s) of this run are "
                                       f"saved in {writer.path}; run the same command again to resume",
                                       status=1) from None
                bar.update()
                nxt = next(queue, None)
                if nxt is not None:
                    pending[task.remote(nxt)] = nxt
    finally:
        _cancel_in_flight(ray, list(pending))


def _cancel_in_flight(ray, refs: list) -> None:  # noqa: ANN001 (the ray module)
    """Cancel those of `refs` whose tasks have not finished; call it only when stopping early (an error, Ctrl-C).
    Cancelling a task whose reply Ray is still processing aborts the driver (ray 2.60.1: "Check failed: it !=
    submissible_tasks_.end() Tried to complete task that was not pending"; CI's pytest died of it when ray_map
    cancelled every ref after a successful get), so finished tasks are left alone."""
    if refs:
        _, in_flight = ray.wait(refs, num_returns=len(refs), timeout=0)
        for ref in in_flight:
            ray.cancel(ref, force=True)


def _ignore_sigint() -> None:
    """In each worker: Ctrl-C reaches the whole process group; only the parent handles it (it saves, then stops
    the workers), so a worker neither prints a traceback nor takes its next trial."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _RowWriter:
    """Appends dict rows to a CSV under an exclusive lock (a second sweep on the same file is refused), writing the
    header once; the columns are the existing header's, else the first row's."""

    def __init__(self, path: Path, specs: list[dict], columns: Sequence[str] = ()):
        self.path = path
        self.count = 0  # rows written by this writer
        self._file = None
        self._writer = None
        self._lock = _lock(path)
        try:
            header, existing = _read(path)
            _check_header(path, header, specs, columns)  # before anything is rewritten
            self._fields = header
            self.kept = finished(existing)  # the rows already done
            if header:  # the file from whole records only: no torn one, no errored row (those trials run again)
                _rewrite(path, self.kept, header)
        except BaseException:
            self.close()
            raise

    def write(self, row: dict) -> None:
        if self._writer is None:
            new = self._fields is None
            self._fields = self._fields or list(row.keys())
            self._file = self.path.open("a", newline="")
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


def _lock(path: Path):  # noqa: ANN202 (an open file, or None: no lock)
    """An exclusive lock on `path`.lock (left in the folder) for the sweep's lifetime; ResumeError if another
    process holds it, or if the folder cannot be written. No lock where there is no fcntl (Windows) or where the
    file system does not support one (some network file systems): there two sweeps on one file are not refused."""
    try:
        import fcntl
    except ImportError:
        return None
    try:
        f = path.with_name(path.name + ".lock").open("w")
    except OSError as err:
        raise ResumeError(f"{path}: cannot write in its folder ({err.strerror})") from None
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        f.close()
        if err.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
            raise ResumeError(f"{path}: another sweep is writing it now; wait for it, or use another folder") from None
        return None  # locks not supported here
    return f


def _rewrite(path: Path, rows: list[dict], fields: list[str]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)
