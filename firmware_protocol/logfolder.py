"""The log folder, described without I/O: file names, meta.json schema, hashes.

One folder per dive, the same for a simulated run, a download and a legacy import
(SPEC.md "Log folder")::

    eeprom.bin  ram.bin  records_2hz.parquet  samples_40hz.parquet  [truth.parquet]  meta.json
    capture.txt  ram.bin  samples_40hz.parquet  meta.json    (a capture of the published
                                                             firmware's serial dump)

``meta.json`` is written last and marks the folder complete; its ``files`` maps every
other file to its SHA-256. The functions here work on bytes and dicts so that readers
outside :mod:`ada_ground` (the analysis) share the checks; :mod:`ada_ground.logfolder`
does the file I/O.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import re
from collections.abc import Mapping
from typing import Any

import pandas as pd

from firmware_protocol import builds
from firmware_protocol import params as _params
from firmware_protocol.errors import DecodeError, ProtocolError

EEPROM_BIN = "eeprom.bin"
RAM_BIN = "ram.bin"
RECORDS_2HZ = "records_2hz.parquet"
SAMPLES_40HZ = "samples_40hz.parquet"
TRUTH = "truth.parquet"
CAPTURE_TXT = "capture.txt"  # the published firmware's serial output, byte for byte
META = "meta.json"
IMAGE_FILES = (EEPROM_BIN, RAM_BIN, CAPTURE_TXT)  # raw bytes as the device held or sent them
FRAME_FILES = (RECORDS_2HZ, SAMPLES_40HZ, TRUTH)
DATA_FILES = IMAGE_FILES + FRAME_FILES
LOG_IDS: dict[int, str] = {1: EEPROM_BIN, 2: RAM_BIN}  # MAVLink log id -> file

SCHEMA = 1
SOURCES = ("sim", "device", "legacy", "published")  # published: a capture of its dump
OBJECT_KEYS = ("download", "capture")  # optional: a download's link stats, a capture's vote
PERSONALITIES = builds.PERSONALITIES
CONTROLLERS = tuple(c.label for c in _params.Controller)
REQUIRED_KEYS = ("source", "personality", "controller", "params", "plan", "seed",
                 "firmware", "files")
REQUIRED_COLUMNS: dict[str, tuple[str, ...]] = {
    RECORDS_2HZ: ("t_s", "z_m", "zdot_m_s", "alpha_cmd_deg", "gamma_deg"),
    SAMPLES_40HZ: ("t_s", "z_m", "gamma_deg"),
    TRUTH: ("t_s",),
}
_SHA256_RE = re.compile(r"^[0-9a-f]{64}$")


def sha256_hex(data: bytes) -> str:
    """Lower-case hex SHA-256 of ``data``."""
    return hashlib.sha256(data).hexdigest()


def _bad(key: str, reason: str) -> ProtocolError:
    return ProtocolError(f"meta.json: key {key!r}: {reason}")


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def validate_meta(meta: object) -> dict[str, Any]:
    """Check a loaded meta dict; return it. Raises :class:`ProtocolError` naming the key."""
    if not isinstance(meta, dict):
        raise ProtocolError(f"meta.json: expected an object, got {type(meta).__name__}")
    for key in REQUIRED_KEYS:
        if key not in meta:
            raise _bad(key, "missing")
    if meta.get("schema", SCHEMA) != SCHEMA:
        raise _bad("schema", f"{meta['schema']!r} is not supported (expected {SCHEMA})")
    for key, allowed in (("source", SOURCES), ("personality", PERSONALITIES),
                         ("controller", CONTROLLERS)):
        if meta[key] not in allowed:
            raise _bad(key, f"{meta[key]!r} is not one of {', '.join(allowed)}")
    p = meta["params"]
    if not isinstance(p, dict):
        raise _bad("params", "expected an object of name: number")
    for name, value in p.items():
        if not isinstance(name, str) or not _is_number(value):
            raise _bad("params", f"entry {name!r}: {value!r} is not a finite number")
    if meta["plan"] is not None and not isinstance(meta["plan"], dict):
        raise _bad("plan", "expected an object or null")
    seed = meta["seed"]
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)):
        raise _bad("seed", f"{seed!r} is not an integer or null")
    if not isinstance(meta["firmware"], str) or not meta["firmware"]:
        raise _bad("firmware", "expected a non-empty string")
    files = meta["files"]
    if not isinstance(files, dict):
        raise _bad("files", "expected an object of file name: sha256")
    for name, digest in files.items():
        if name not in DATA_FILES:
            raise _bad("files", f"{name!r} is not a log folder file ({', '.join(DATA_FILES)})")
        if not isinstance(digest, str) or not _SHA256_RE.match(digest):
            raise _bad("files", f"{name}: {digest!r} is not a lower-case hex sha256")
    for key in OBJECT_KEYS:
        if key in meta and not isinstance(meta[key], dict):
            raise _bad(key, "expected an object")
    return meta


def build_meta(*, source: str, personality: str, controller: str, params: Mapping[str, float],
               plan: Mapping[str, Any] | None, seed: int | None, firmware: str,
               files: Mapping[str, str] | None = None, **extra: Any) -> dict[str, Any]:
    """A meta dict with every required key; ``params`` is checked against the table.

    ``files`` may be left out: :func:`ada_ground.logfolder.write_log_folder` fills it
    with the SHA-256 of what it writes. ``extra`` (e.g. ``download`` stats) is kept."""
    meta: dict[str, Any] = {
        "schema": SCHEMA, "source": source, "personality": personality,
        "controller": controller, "params": _params.validate(params),
        "plan": None if plan is None else dict(plan), "seed": seed, "firmware": firmware,
        "files": dict(files or {}),
    }
    meta.update(extra)
    return validate_meta(meta)


def dump_meta(meta: Mapping[str, Any]) -> bytes:
    """meta.json bytes: validated, sorted keys, indented, UTF-8, trailing newline."""
    validate_meta(dict(meta))
    try:
        text = json.dumps(meta, indent=2, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ProtocolError(f"meta.json: not serialisable: {exc}") from None
    return (text + "\n").encode("utf-8")


def load_meta(data: bytes) -> dict[str, Any]:
    """Parse and validate meta.json bytes."""
    try:
        meta = json.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise DecodeError(META, exc.start, "not UTF-8") from None
    except json.JSONDecodeError as exc:
        raise DecodeError(META, exc.pos, f"not JSON: {exc.msg}") from None
    except (ValueError, RecursionError) as exc:  # 5000-digit numbers, deep nesting
        raise DecodeError(META, 0, f"not acceptable JSON: {exc}") from None
    return validate_meta(meta)


def check_frame(name: str, frame: object) -> pd.DataFrame:
    """A frame file's DataFrame with its required columns, else :class:`ProtocolError`."""
    if name not in REQUIRED_COLUMNS:
        raise ProtocolError(f"{name}: not a frame file ({', '.join(FRAME_FILES)})")
    if not isinstance(frame, pd.DataFrame):
        raise ProtocolError(f"{name}: expected a DataFrame, got {type(frame).__name__}")
    missing = [c for c in REQUIRED_COLUMNS[name] if c not in frame.columns]
    if missing:
        raise ProtocolError(f"{name}: missing columns {', '.join(missing)}")
    return frame


def frame_to_parquet(name: str, frame: pd.DataFrame) -> bytes:
    """Parquet bytes (pyarrow) of a checked frame, without the pandas index."""
    check_frame(name, frame)
    buf = io.BytesIO()
    try:
        frame.to_parquet(buf, engine="pyarrow", index=False)
    except (TypeError, ValueError, ImportError) as exc:
        raise ProtocolError(f"{name}: cannot write parquet: {exc}") from None
    return buf.getvalue()


def frame_from_parquet(name: str, data: bytes) -> pd.DataFrame:
    """The DataFrame in parquet bytes, checked for its required columns."""
    try:
        frame = pd.read_parquet(io.BytesIO(data), engine="pyarrow")
    except Exception as exc:  # pyarrow raises several unrelated types for bad bytes
        raise DecodeError(name, 0, f"not a readable parquet file: {exc}") from None
    return check_frame(name, frame)


def verify(meta: Mapping[str, Any], blobs: Mapping[str, bytes]) -> None:
    """Every file listed in ``meta['files']`` is present in ``blobs`` with that SHA-256."""
    for name, digest in meta["files"].items():
        if name not in blobs:
            raise ProtocolError(f"{name}: listed in meta.json but missing")
        actual = sha256_hex(blobs[name])
        if actual != digest:
            raise ProtocolError(f"{name}: sha256 {actual} does not match meta.json {digest}")


def decode_folder(meta_bytes: bytes, blobs: Mapping[str, bytes]
                  ) -> tuple[dict[str, Any], dict[str, pd.DataFrame], dict[str, bytes]]:
    """Check a folder's contents given as bytes: (meta, frames by file, images by file)."""
    meta = load_meta(meta_bytes)
    verify(meta, blobs)
    frames = {n: frame_from_parquet(n, blobs[n]) for n in meta["files"] if n in FRAME_FILES}
    images = {n: bytes(blobs[n]) for n in meta["files"] if n in IMAGE_FILES}
    return meta, frames, images
