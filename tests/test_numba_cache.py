"""lipctl.numba_cache: every cached kernel of the project is stamped with the whole project's source, so that an
edit to any module (a callee, a constant) recompiles its callers instead of leaving them running old code."""

from __future__ import annotations

import importlib
import pkgutil

import pytest
from numba.core.registry import CPUDispatcher

import lipctl
import sim3d
from lipctl import numba_cache


def _cached_kernels():
    for pkg in (lipctl, sim3d):
        for info in pkgutil.walk_packages(pkg.__path__, prefix=f"{pkg.__name__}."):  # sub-packages too
            mod = importlib.import_module(info.name)
            for obj in vars(mod).values():
                if isinstance(obj, CPUDispatcher) and obj.__module__ == mod.__name__ and obj._cache is not None:
                    impl = getattr(obj._cache, "_impl", None)
                    if impl is not None:
                        yield f"{mod.__name__}.{obj.py_func.__name__}", impl._locator


def test_every_cached_kernel_uses_the_project_stamp():
    assert numba_cache.install()  # the pinned numba still has the locator list it extends
    kernels = dict(_cached_kernels())
    assert "sim3d.control.gait_kernel.gait_tick" in kernels and "lipctl.policy.lookup" in kernels
    for name, locator in kernels.items():
        assert isinstance(locator, numba_cache._ProjectStamped), name
        assert locator.get_source_stamp() == numba_cache.project_stamp(), name


def test_the_stamp_follows_every_file_of_the_project(tmp_path, monkeypatch):
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        d.mkdir()
        (d / "m.py").write_text("X = 1\n")
    monkeypatch.setattr(numba_cache, "PACKAGE_DIRS", (a, b))
    before = numba_cache.project_stamp()
    (b / "m.py").write_text("X = 22\n")  # a change in the other package
    assert numba_cache.project_stamp() != before
    (b / "m.py").write_text("X = 1\n")
    assert numba_cache.project_stamp() == before


@pytest.mark.parametrize("outside", ["/usr/lib/python3/dist-packages/x.py", "<ipython-input-1>"])
def test_files_outside_the_project_keep_numba_s_own_locators(outside):
    assert not numba_cache._in_project(outside)


def test_cache_files_are_written_under_the_lock_and_read_back(tmp_path):
    """A save waits while another process holds the kernel's cache lock (numba's own save is not atomic across
    processes: numba issues #4807, #10128), and an entry saved so is loaded back."""
    import threading

    from numba.core import caching

    assert caching.IndexDataCacheFile is numba_cache.LockedIndexDataCacheFile
    cache = numba_cache.LockedIndexDataCacheFile(str(tmp_path), "kernel-1.py311", "stamp")
    saved = threading.Event()
    with numba_cache.cache_lock(cache._index_path, exclusive=True):  # as another process would hold it
        t = threading.Thread(target=lambda: (cache.save(("sig", "target"), b"code"), saved.set()))
        t.start()
        assert not saved.wait(0.5)  # blocked on the lock
    t.join(5.0)
    assert saved.is_set()
    assert cache.load(("sig", "target")) == b"code"
    assert (tmp_path / "kernel-1.py311.nbi.lock").exists()
