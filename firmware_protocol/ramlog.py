"""RAM log: the 40 Hz ``(z, gamma)`` samples as an image with header and CRC-32.

The published firmware keeps 2560 ``(z [m], gamma [deg])`` pairs in RAM (C ``double``,
64-bit on the Teensy 3.x) and only prints them (see :mod:`firmware_protocol.textdump`).
Our image stores them with a header and CRC; the simulated agent serves it as log id 2.
Layout 1 stores float32 (half the size, ~0.1 um at 3 m), layout 2 float64 (the sketch's
doubles bit for bit). Little-endian (SPEC.md "Log formats"):

    off size type     field
      0    4 char[4]  magic b"ADAR"
      4    1 u8       format version (1)
      5    1 u8       record layout (1: float32 z_m, gamma_deg; 2: float64 both)
      6    2 u16      header size (32)
      8    4 u32      sample period [us] (25 000)
     12    4 u32      record count n (<= 144 000, one hour at 40 Hz)
     16    4 u32      dive start [ms since boot] (0 = unknown)
     20    8 u8[8]    parameter snapshot hash (_layout.param_hash)
     28    4 u32      CRC-32 (zlib) of the image without these 4 bytes
     32   r*n         records, r = 8 (layout 1) or 16 (layout 2)
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pandas as pd

from firmware_protocol._layout import (
    PARAM_HASH_SIZE,
    as_bytes,
    as_column,
    check_uint,
    crc32_without,
    frozen,
    same_array,
    unpack,
)
from firmware_protocol.errors import DecodeError, EncodeError

FORMAT = "ram-log"
MAGIC = b"ADAR"
VERSION = 1
LAYOUT = 1  # default
HEADER = struct.Struct("<4sBBHIII8sI")
HEADER_SIZE = HEADER.size  # 32
CRC_OFFSET = 28
LAYOUTS: dict[int, np.dtype] = {
    1: np.dtype([("z_m", "<f4"), ("gamma_deg", "<f4")]),
    2: np.dtype([("z_m", "<f8"), ("gamma_deg", "<f8")]),
}
RECORD = LAYOUTS[1]
RECORD_SIZE = RECORD.itemsize  # 8 (layout 1)
_NATIVE = {1: np.float32, 2: np.float64}
PERIOD_US = 25_000
FIRMWARE_RECORDS = 2560  # the published firmware's array: 64 s at 40 Hz
MAX_RECORDS = 144_000
NO_HASH = b"\0" * PARAM_HASH_SIZE


@dataclass(frozen=True, slots=True, eq=False)
class RamLog:
    """Decoded RAM log: ``samples`` is (n, 2) read-only (z_m, gamma_deg), float32 in
    layout 1, float64 in layout 2."""

    samples: np.ndarray
    period_us: int = PERIOD_US
    dive_start_ms: int = 0
    param_hash: bytes = NO_HASH
    layout: int = LAYOUT

    def __post_init__(self) -> None:
        if self.layout not in LAYOUTS:
            raise EncodeError(FORMAT, f"unknown layout {self.layout!r}")
        s = np.asarray(self.samples)
        if s.ndim != 2 or s.shape[1] != 2 or s.shape[0] > MAX_RECORDS:
            raise EncodeError(FORMAT, f"samples must be (n <= {MAX_RECORDS}, 2), got {s.shape}")
        with np.errstate(over="ignore"):
            object.__setattr__(self, "samples", frozen(s, _NATIVE[self.layout]))
        check_uint(FORMAT, "period_us", self.period_us, 32)
        if self.period_us == 0:
            raise EncodeError(FORMAT, "period_us must be > 0")
        check_uint(FORMAT, "dive_start_ms", self.dive_start_ms, 32)
        if not isinstance(self.param_hash, bytes) or len(self.param_hash) != PARAM_HASH_SIZE:
            raise EncodeError(FORMAT, f"param_hash must be {PARAM_HASH_SIZE} bytes")

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, RamLog) and same_array(self.samples, other.samples)
                and (self.period_us, self.dive_start_ms, self.param_hash, self.layout)
                == (other.period_us, other.dive_start_ms, other.param_hash, other.layout))

    __hash__ = None  # type: ignore[assignment]

    @property
    def n_records(self) -> int:
        return int(self.samples.shape[0])

    @property
    def period_s(self) -> float:
        return self.period_us * 1e-6


def from_values(z_m: npt.ArrayLike, gamma_deg: npt.ArrayLike, *, period_us: int = PERIOD_US,
                dive_start_ms: int = 0, param_hash: bytes = NO_HASH, layout: int = LAYOUT
                ) -> RamLog:
    """A RAM log from per-sample values (shape (n,)): float32 (layout 1) or float64
    (layout 2, the published sketch's doubles)."""
    z = as_column(FORMAT, "z_m", z_m)
    g = as_column(FORMAT, "gamma_deg", gamma_deg, z.shape[0])
    if layout not in LAYOUTS:
        raise EncodeError(FORMAT, f"unknown layout {layout!r}")
    both = np.stack([z, g], axis=1)
    with np.errstate(over="ignore"):
        s = both.astype(_NATIVE[layout])
    if np.any(np.isinf(s) & np.isfinite(both)):
        raise EncodeError(FORMAT, "values overflow float32")
    return RamLog(s, period_us, dive_start_ms, param_hash, layout)


def encode(log: RamLog) -> bytes:
    """The image: header, then n records of two little-endian float32."""
    if not isinstance(log, RamLog):
        raise EncodeError(FORMAT, f"expected RamLog, got {type(log).__name__}")
    body = np.empty(log.n_records, dtype=LAYOUTS[log.layout])
    body["z_m"] = log.samples[:, 0]
    body["gamma_deg"] = log.samples[:, 1]
    head = HEADER.pack(MAGIC, VERSION, log.layout, HEADER_SIZE, log.period_us, log.n_records,
                       log.dive_start_ms, log.param_hash, 0)
    image = bytearray(head + body.tobytes())
    struct.pack_into("<I", image, CRC_OFFSET, crc32_without(bytes(image), CRC_OFFSET,
                                                            CRC_OFFSET + 4))
    return bytes(image)


def decode(data: bytes) -> RamLog:
    """Decode and check an image; every problem is a :class:`DecodeError` with its offset."""
    data = as_bytes(FORMAT, data)
    if data and data.count(0xFF) == len(data):
        raise DecodeError(FORMAT, 0, "erased (all 0xFF): no RAM log")
    magic, version, layout, hsize, period_us, n, start_ms, phash, crc = unpack(
        FORMAT, HEADER, data)
    if magic != MAGIC:
        raise DecodeError(FORMAT, 0, f"bad magic {magic!r}, expected {MAGIC!r}")
    if version != VERSION:
        raise DecodeError(FORMAT, 4, f"unsupported format version {version}")
    if layout not in LAYOUTS:
        raise DecodeError(FORMAT, 5, f"unknown record layout {layout}")
    if hsize != HEADER_SIZE:
        raise DecodeError(FORMAT, 6, f"header size {hsize}, expected {HEADER_SIZE}")
    if n > MAX_RECORDS:
        raise DecodeError(FORMAT, 12, f"record count {n} exceeds {MAX_RECORDS}")
    rec_dtype = LAYOUTS[layout]
    want = HEADER_SIZE + rec_dtype.itemsize * n
    if len(data) != want:
        raise DecodeError(FORMAT, min(len(data), want),
                          f"image is {len(data)} bytes, {n} records need {want}")
    computed = crc32_without(data, CRC_OFFSET, CRC_OFFSET + 4)
    if computed != crc:
        raise DecodeError(FORMAT, CRC_OFFSET,
                          f"CRC-32 mismatch: stored {crc:08x}, computed {computed:08x}")
    if period_us == 0:
        raise DecodeError(FORMAT, 8, "sample period is 0")
    rec = np.frombuffer(data, dtype=rec_dtype, count=n, offset=HEADER_SIZE)
    samples = np.stack([rec["z_m"], rec["gamma_deg"]], axis=1) if n else np.empty((0, 2))
    return RamLog(samples, period_us, start_ms, phash, layout)


def to_frame(log: RamLog) -> pd.DataFrame:
    """40 Hz frame ``t_s, z_m, gamma_deg`` with t_s = i * period (float64 values)."""
    with np.errstate(invalid="ignore"):  # a signalling-NaN float32 widens to NaN quietly
        z, gamma = (log.samples[:, i].astype(np.float64) for i in (0, 1))
    return pd.DataFrame({
        "t_s": np.arange(log.n_records, dtype=np.float64) * log.period_s,
        "z_m": z,
        "gamma_deg": gamma,
    })
