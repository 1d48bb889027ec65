"""Write and read a dive's log folder on disk (layout: :mod:`firmware_protocol.logfolder`).

Writing is atomic per file: each file goes to ``NAME.tmp-<pid>`` in the same folder, is
flushed and fsynced, then renamed over its final name; ``meta.json`` goes last, so a
folder with a ``meta.json`` is complete and a crash leaves at most temporary files.
Reading checks every file against the SHA-256 in ``meta.json``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import pandas as pd

from ada_ground.atomic import write_atomic
from ada_ground.errors import (
    LogFolderCorruptError,
    LogFolderError,
    LogFolderExistsError,
    LogFolderIncompleteError,
)
from firmware_protocol import logfolder as lf
from firmware_protocol.errors import ProtocolError

MAX_FILE_BYTES = 1 << 30  # refuse to read a file larger than 1 GiB


@dataclass(frozen=True, slots=True)
class LogFolder:
    """A read, verified log folder: frames and raw images keyed by file name."""

    path: Path
    meta: Mapping[str, Any]
    frames: Mapping[str, pd.DataFrame]
    images: Mapping[str, bytes]

    @property
    def records_2hz(self) -> pd.DataFrame | None:
        return self.frames.get(lf.RECORDS_2HZ)

    @property
    def samples_40hz(self) -> pd.DataFrame | None:
        return self.frames.get(lf.SAMPLES_40HZ)

    @property
    def truth(self) -> pd.DataFrame | None:
        return self.frames.get(lf.TRUTH)


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a fsynced temporary file and a rename."""
    try:
        write_atomic(path, data)
    except OSError as exc:
        raise LogFolderError(path, f"cannot write: {exc.strerror or exc}") from None


def _serialise(images: Mapping[str, bytes], frames: Mapping[str, pd.DataFrame]
               ) -> dict[str, bytes]:
    blobs: dict[str, bytes] = {}
    for name, data in images.items():
        if name not in lf.IMAGE_FILES:
            raise LogFolderError(name, f"not an image file ({', '.join(lf.IMAGE_FILES)})")
        if not isinstance(data, bytes | bytearray | memoryview):
            raise LogFolderError(name, f"expected bytes, got {type(data).__name__}")
        blobs[name] = bytes(data)
    for name, frame in frames.items():
        if name not in lf.FRAME_FILES:
            raise LogFolderError(name, f"not a frame file ({', '.join(lf.FRAME_FILES)})")
        try:
            blobs[name] = lf.frame_to_parquet(name, frame)
        except ProtocolError as exc:
            raise LogFolderError(name, str(exc)) from None
    return blobs


def write_log_folder(out_dir: str | os.PathLike[str], images: Mapping[str, bytes],
                     frames: Mapping[str, pd.DataFrame], meta: Mapping[str, Any], *,
                     overwrite: bool = False) -> Path:
    """Write one dive's folder; ``meta['files']`` is filled with the SHA-256 of each file.

    ``images`` maps ``eeprom.bin`` / ``ram.bin`` to raw bytes, ``frames`` maps the parquet
    names to DataFrames. Everything is serialised and checked before the first byte is
    written. A folder that already has ``meta.json`` is refused unless ``overwrite``;
    then its ``meta.json`` is removed first, so it reads as incomplete until done."""
    out = Path(out_dir)
    blobs = _serialise(images, frames)
    full = dict(meta)
    full["files"] = {name: lf.sha256_hex(data) for name, data in blobs.items()}
    try:
        meta_bytes = lf.dump_meta(full)
    except ProtocolError as exc:
        raise LogFolderError(out / lf.META, str(exc)) from None
    meta_path = out / lf.META
    try:
        if meta_path.exists():
            if not overwrite:
                raise LogFolderExistsError(out, "already holds a complete log folder (meta.json);"
                                           " choose another --out, or --overwrite to replace it")
            meta_path.unlink()
            _fsync_dir(out)
        out.mkdir(parents=True, exist_ok=True)
        for name in lf.DATA_FILES:  # files of an earlier attempt that meta will not list
            if name not in blobs:
                (out / name).unlink(missing_ok=True)
        for name in (*lf.DATA_FILES, lf.META):  # temporaries left by a killed writer
            for stale in out.glob(f"{name}.tmp-*"):
                stale.unlink(missing_ok=True)
    except OSError as exc:
        raise LogFolderError(out, f"cannot prepare folder: {exc.strerror or exc}") from None
    for name, data in blobs.items():
        atomic_write(out / name, data)
    atomic_write(meta_path, meta_bytes)
    _fsync_dir(out)
    return out


def _read(path: Path) -> bytes:
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise LogFolderCorruptError(path, f"{size} bytes, more than {MAX_FILE_BYTES}")
        return path.read_bytes()
    except FileNotFoundError:
        raise LogFolderCorruptError(path, "listed in meta.json but missing") from None
    except OSError as exc:
        raise LogFolderCorruptError(path, f"cannot read: {exc.strerror or exc}") from None


def read_log_folder(path: str | os.PathLike[str]) -> LogFolder:
    """Read and verify a complete folder; errors name the folder and the file."""
    folder = Path(path)
    if not folder.is_dir():
        raise LogFolderError(folder, "not a directory")
    meta_path = folder / lf.META
    if not meta_path.is_file():
        raise LogFolderIncompleteError(folder, "no meta.json: incomplete or not a log folder")
    meta_bytes = _read(meta_path)
    try:
        names = lf.load_meta(meta_bytes)["files"]
    except ProtocolError as exc:
        raise LogFolderCorruptError(meta_path, str(exc)) from None
    blobs = {name: _read(folder / name) for name in names}
    try:
        meta, frames, images = lf.decode_folder(meta_bytes, blobs)
    except ProtocolError as exc:
        raise LogFolderCorruptError(folder, str(exc)) from None
    return LogFolder(folder, MappingProxyType(meta), MappingProxyType(frames),
                     MappingProxyType(images))
