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
