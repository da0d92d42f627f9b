"""Checking, before a long run, that an output file can be written (shared by lipctl.train and sim3d.cli)."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path


def check_writable(path: Path) -> None:
    """OSError (with its strerror) unless `path` can be written: not a folder, its folder takes a probe file (a real
    write, since os.access says yes to root even where nothing can be made, e.g. /proc), an existing file is
    writable."""
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR))
    probe_folder(path.parent)
    if path.exists() and not os.access(path, os.W_OK):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))


def probe_folder(folder: Path) -> None:
    """Make and remove a file of a fresh name in `folder` (OSError if that cannot be done)."""
    with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-probe-"):
        pass
