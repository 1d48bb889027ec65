"""Atomic file output: write ``NAME.tmp-<pid>``, fsync, rename over ``NAME``."""

from __future__ import annotations

import os
from pathlib import Path

from analysis.errors import OutputError


def temp_name(path: Path) -> Path:
    """The temporary sibling that becomes ``path`` on rename."""
    return path.with_name(f"{path.name}.tmp-{os.getpid()}")


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; the old file stays until the rename."""
    p = Path(path)
    tmp = temp_name(p)
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(p, f"cannot write: {exc.strerror}") from None
    return p


def commit_temp(tmp: Path, path: Path) -> Path:
    """fsync and rename a finished temporary file (written by a library) onto ``path``."""
    try:
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(path, f"cannot write: {exc.strerror}") from None
    return path


def ensure_dir(path: str | Path) -> Path:
    """Create the output directory (and parents); an existing file there is an error."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(p, f"cannot create output directory: {exc.strerror}") from None
    if not p.is_dir():
        raise OutputError(p, "not a directory")
    return p
