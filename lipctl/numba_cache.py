"""numba's on-disk cache of this project's kernels, made stale by any change to the project's source.

numba (0.68) keys a cached kernel (`@njit(cache=True)`) on the source of its own file only. A kernel that calls a
kernel of another module (sim3d.control.gait_kernel calls sim3d.robot.leg_ik's and sim3d.robot.sensors') or reads a
constant from one (sim3d.robot.sensors.MIN_CONTACT_FORCE_N) is compiled with that code and value inside it, and would go
on running them after the other module changed, until its own file changed too. Here the stamp of every cached kernel of
`lipctl` and `sim3d` is instead a hash of all the source files of both packages: any edit recompiles them all
at their next use (some seconds, once), and nothing runs stale.

`install()` (run by importing this module, which both packages' `__init__` do before any kernel is defined)
puts these locators ahead of numba's own ones with the same cache folders (NUMBA_CACHE_DIR if set, else the
package's __pycache__, else numba's user-wide folder).

It also makes numba read and write each kernel's cache files under a lock (`LockedIndexDataCacheFile`). numba saves
a new entry as: read the index, pick the first free data-file name, write the index, write the data file; two
processes compiling the same kernel at once (a sweep's workers, the first run after an edit) can then map a
signature to the other one's machine code, and every later run that loads it crashes (numba issues #4807 and
#10128, open). Seen here on 2026-12-25: `python -m tools.edge_bias --workers 2` right after an edit to
sim3d/control/observe.py left `any_contact_between` segfaulting in every process until __pycache__ was cleared.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import warnings
from pathlib import Path

try:
    import fcntl  # POSIX; elsewhere the cache files are used unlocked, as numba does
except ImportError:  # pragma: no cover (Windows)
    fcntl = None

from numba.core import caching

PACKAGE_DIRS = tuple(p for p in (Path(__file__).resolve().parent, Path(__file__).resolve().parent.parent / "sim3d")
                     if p.is_dir())  # lipctl and sim3d, side by side in a checkout and in an install


def project_files() -> tuple[Path, ...]:
    """Every Python source file of the packages whose kernels are stamped, sub-packages included (sorted)."""
    return tuple(sorted(f for d in PACKAGE_DIRS for f in d.rglob("*.py")))


@functools.lru_cache(maxsize=16)
def _hash(versions: tuple[tuple[str, int, int], ...]) -> str:
    """sha256 over the contents of the files (path, mtime_ns, size: the key that says when to read them again)."""
    h = hashlib.sha256()
    for path, _, _ in versions:
        h.update(path.encode())
        h.update(Path(path).read_bytes())
    return h.hexdigest()


def project_stamp() -> str:
    """The stamp every cached kernel of the project is keyed on: a hash of all its source files."""
    versions = []
    for f in project_files():
        st = f.stat()
        versions.append((str(f), st.st_mtime_ns, st.st_size))
    return _hash(tuple(versions))


def _in_project(py_file: str) -> bool:
    path = Path(py_file).resolve()
    return any(d in path.parents for d in PACKAGE_DIRS)  # sub-packages (sim3d.control, ...) too


class _ProjectStamped:
    """A numba cache locator for the project's files whose freshness is project_stamp()."""

    def get_source_stamp(self) -> str:
        return project_stamp()

    @classmethod
    def from_function(cls, py_func, py_file):  # noqa: ANN001, ANN206
        if not _in_project(py_file):
            return None
        return super().from_function(py_func, py_file)


class UserProvidedLocator(_ProjectStamped, caching.UserProvidedCacheLocator):
    """NUMBA_CACHE_DIR, when set."""


class InTreeLocator(_ProjectStamped, caching.InTreeCacheLocator):
    """The package's __pycache__ folder."""


class UserWideLocator(_ProjectStamped, caching.UserWideCacheLocator):
    """numba's user-wide cache folder (a package folder that cannot be written)."""


@contextlib.contextmanager
def cache_lock(index_path: str, exclusive: bool):  # noqa: ANN201 (a context manager)
    """An advisory lock (fcntl.flock) on `index_path`.lock for as long as the block runs: exclusive for a writer,
    shared for readers. A lock file that cannot be made or written (a read-only folder) is opened for reading, on
    which flock works as well; no lock where fcntl is missing or the file cannot be opened at all."""
    f = None
    if fcntl is not None:
        for mode in ("a+b", "rb"):
            try:
                f = open(index_path + ".lock", mode)  # noqa: SIM115 (held across the yield)
                break
            except OSError:
                continue
    if f is None:
        yield
        return
    with f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)


class LockedIndexDataCacheFile(caching.IndexDataCacheFile):
    """numba's index and data files of one kernel's cache, each save (index and data together) under an exclusive
    lock and each load under a shared one (the module's docstring)."""

    def save(self, key, data):  # noqa: ANN001, ANN201 (numba's signature)
        with cache_lock(self._index_path, exclusive=True):
            return super().save(key, data)

    def load(self, key):  # noqa: ANN001, ANN201
        with cache_lock(self._index_path, exclusive=False):
            return super().load(key)


LOCATORS = ((UserProvidedLocator, caching.UserProvidedCacheLocator), (InTreeLocator, caching.InTreeCacheLocator),
            (UserWideLocator, caching.UserWideCacheLocator))


def install() -> bool:
    """Put each project locator just ahead of the numba locator it specialises and lock the cache files
    (LockedIndexDataCacheFile; idempotent). Returns False, with
    a warning, if this numba has no such list (a version other than the pinned one): its per-file stamps then
    stand, and tests/test_numba_cache.py fails."""
    caching.IndexDataCacheFile = LockedIndexDataCacheFile  # numba.core.caching.Cache builds its file by this name
    classes = getattr(getattr(caching, "CacheImpl", None), "_locator_classes", None)  # no public API to extend it
    if not isinstance(classes, list) or not all(base in classes for _, base in LOCATORS):
        warnings.warn("lipctl.numba_cache: this numba's cache locators are not the expected ones; a kernel may "
                      "keep running another module's old code after an edit until __pycache__ is cleared",
                      RuntimeWarning, stacklevel=2)
        return False
    for ours, base in LOCATORS:
        if ours not in classes:
            classes.insert(classes.index(base), ours)
    return True


install()
