"""Layout helpers shared by the log formats: read-only arrays, CRC-32, parameter hash.

Nothing here knows a format; each format module declares its own layout and uses
these to build, check and compare images. All checks raise :class:`DecodeError` /
:class:`EncodeError` naming the format, never ``struct.error`` or ``IndexError``.
"""

from __future__ import annotations

import hashlib
import math
import struct
import zlib
from collections.abc import Mapping

import numpy as np
import numpy.typing as npt

from firmware_protocol.errors import DecodeError, EncodeError

PARAM_HASH_SIZE = 8  # bytes of SHA-256 kept in image headers


def frozen(a: npt.ArrayLike, dtype: npt.DTypeLike) -> np.ndarray:
    """A read-only C-contiguous copy of ``a`` as ``dtype``."""
    out = np.array(a, dtype=dtype, copy=True, order="C")
    out.flags.writeable = False
    return out


def same_array(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit-exact equality of two arrays (NaN equals the same NaN)."""
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def crc32_without(data: bytes, start: int, stop: int) -> int:
    """CRC-32 (zlib) of ``data`` with the bytes ``[start, stop)`` left out (the CRC field)."""
    return zlib.crc32(data[stop:], zlib.crc32(data[:start])) & 0xFFFFFFFF


def unpack(fmt_name: str, st: struct.Struct, data: bytes, offset: int = 0) -> tuple:
    """``st.unpack_from`` that reports a short buffer as :class:`DecodeError`."""
    if len(data) < offset + st.size:
        raise DecodeError(fmt_name, len(data),
                          f"truncated: need {offset + st.size} bytes, have {len(data)}")
    return st.unpack_from(data, offset)


def as_bytes(fmt_name: str, data: object) -> bytes:
    """Accept bytes-like input only; anything else is a :class:`DecodeError`."""
    if isinstance(data, bytes | bytearray | memoryview):
        return bytes(data)
    raise DecodeError(fmt_name, 0, f"expected bytes, got {type(data).__name__}")


def as_column(fmt_name: str, name: str, values: npt.ArrayLike, n: int | None = None
              ) -> np.ndarray:
    """``values`` as a 1-D float64 array (of length ``n`` if given), else :class:`EncodeError`."""
    try:
        a = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise EncodeError(fmt_name, f"{name}: not numbers ({exc})") from None
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise EncodeError(fmt_name, f"{name}: expected 1-D values, got shape {a.shape}")
    if n is not None and a.shape[0] != n:
        raise EncodeError(fmt_name, f"{name}: {a.shape[0]} values, expected {n}")
    return a


def param_hash(params: Mapping[str, float]) -> bytes:
    """First 8 bytes of SHA-256 over the snapshot: for each name in sorted order, the
    name NUL-padded to 16 bytes then the value as little-endian float32 (MAVLink's
    PARAM_VALUE representation; INT32 values converted, exact below 2**24)."""
    chunks = []
    for name in sorted(params):
        raw = name.encode("ascii", "replace")
        if len(raw) > 16:
            raise EncodeError("param_hash", f"parameter name {name!r} is longer than 16")
        value = float(params[name])
        if not math.isfinite(value):
            raise EncodeError("param_hash", f"parameter {name}: {value!r} is not finite")
        try:
            packed = struct.pack("<f", value)
        except OverflowError:
            raise EncodeError("param_hash", f"parameter {name}: {value!r} overflows float32"
                              ) from None
        chunks.append(raw.ljust(16, b"\0") + packed)
    return hashlib.sha256(b"".join(chunks)).digest()[:PARAM_HASH_SIZE]


def check_uint(fmt_name: str, name: str, value: int, bits: int) -> int:
    """``value`` as an unsigned integer that fits ``bits``, else :class:`EncodeError`."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise EncodeError(fmt_name, f"{name}: {value!r} is not an integer")
    if not 0 <= int(value) < (1 << bits):
        raise EncodeError(fmt_name, f"{name}: {value!r} does not fit {bits} unsigned bits")
    return int(value)
