"""Atomic file writes: ``NAME.tmp-<pid>`` created with its mode, fsynced, renamed over ``NAME``.

A reader (or a later run after ``kill -9``) sees the old file or the new one, never half of
either. The temporary is removed on any failure; ``OSError`` reaches the caller, which
turns it into its own error naming the file. This is the one atomic writer: log folders,
the download's partial state, the agent's flash and the report's files all use it.
"""

from __future__ import annotations

import os
from pathlib import Path


def temp_name(path: Path) -> Path:
    """The temporary sibling that becomes ``path`` on rename."""
    return path.with_name(f"{path.name}.tmp-{os.getpid()}")


def write_atomic(path: Path, data: bytes, mode: int = 0o644) -> None:
    """Write ``data`` to ``path``; the file has ``mode`` from its first byte on."""
    tmp = temp_name(path)
    tmp.unlink(missing_ok=True)  # a leftover of an earlier run with this pid
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
        finally:
            os.close(fd)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    commit_temp(tmp, path)


def commit_temp(tmp: Path, path: Path) -> None:
    """fsync and rename a finished temporary file (written by us, or by a library such
    as Rerun's recording) onto ``path``; the temporary is removed on failure."""
    try:
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def replace_dir(new: Path, path: Path) -> None:
    """Put the finished folder ``new`` in the place of ``path`` (a sibling, same file
    system). Linux swaps the two in one step (``renameat2`` with ``RENAME_EXCHANGE``), so a
    reader sees the old folder or the new one; ``new`` then holds the old contents and is
    removed. Elsewhere the old folder is first renamed aside (a crash in between leaves it
    as ``NAME.old-<pid>``). A ``path`` that does not exist is a plain rename."""
    import shutil

    if not path.exists():
        os.rename(new, path)
        return
    if not _exchange(new, path):
        aside = path.with_name(f"{path.name}.old-{os.getpid()}")
        os.rename(path, aside)
        os.rename(new, path)
        new = aside
    shutil.rmtree(new)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False if unsupported."""
    import ctypes
    import sys

    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    if rc != 0:
        err = ctypes.get_errno()
        if err in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: not on this file system
            return False
        raise OSError(err, os.strerror(err), str(b))
    return True
