"""The report's file output over :mod:`ada_ground.atomic` (the one atomic writer), with
errors as :class:`~analysis.errors.OutputError` naming the file."""

from __future__ import annotations

from pathlib import Path

from ada_ground import atomic
from analysis.errors import OutputError

temp_name = atomic.temp_name


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; the old file stays until the rename."""
    p = Path(path)
    try:
        atomic.write_atomic(p, data)
    except OSError as exc:
        raise OutputError(p, f"cannot write: {exc.strerror}") from None
    return p


def commit_temp(tmp: Path, path: Path) -> Path:
    """fsync and rename a finished temporary file (written by a library) onto ``path``."""
    try:
        atomic.commit_temp(tmp, path)
    except OSError as exc:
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
