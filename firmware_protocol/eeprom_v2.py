"""EEPROM v2: our 2 Hz log in the same 2048 bytes, with a header, scaled int16 and CRC-32.

Layout (little-endian, SPEC.md "Log formats"):

    off size type        field
      0    4 char[4]     magic b"ADA2"
      4    1 u8          format version (2)
      5    1 u8          record layout (1: six int16, 2: four int16; see LAYOUTS)
      6    2 u16         header size (64)
      8    2 u16         sample period [ms] (500)
     10    2 u16         record count n (<= capacity of the layout: 165 or 248)
     12    4 u32         dive start [unix s] (0 = unknown)
     16    4 u32         dive start [ms since boot]
     20    8 u8[8]       parameter snapshot hash (_layout.param_hash)
     28   12 u16[6]      LSB mantissa m per field, layout order (unused 0)
     40    6 i8[6]       LSB exponent e per field: one count is m * 10**e units
     46    1 u8          controller (CTRL_KIND; 255 = unknown)
     47    1 u8          profile (PROF_KIND; 255 = unknown)
     48   12 u8[12]      reserved, 0
     60    4 u32         CRC-32 (zlib) of all 2048 bytes except these 4
     64  n*r             records: r = 12 (layout 1) or 8 (layout 2); then 0x00 to 2048

A field is stored as round(value / LSB) in int16; -32768 means "not available" (NaN).
Default LSBs (DEFAULT_SCALES) give: z 0.1 mm (+-3.28 m, the sensor's whole range),
zdot 0.02 mm/s (+-0.655 m/s), angles 0.002 deg (+-65.5 deg), sigma 1e-4 m/s^2
(+-3.28 m/s^2), d_hat 2e-5 N/s (+-0.655 N/s).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping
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
    param_hash,
    same_array,
    unpack,
)
from firmware_protocol.errors import DecodeError, EncodeError

FORMAT = "eeprom-v2"
MAGIC = b"ADA2"
VERSION = 2
IMAGE_SIZE = 2048
HEADER = struct.Struct("<4sBBHHHII8s6H6bBB12sI")
HEADER_SIZE = HEADER.size  # 64
CRC_OFFSET = 60
MANTISSA_OFFSET = 28
EXPONENT_OFFSET = 40
PERIOD_MS = 500
MISSING = -32768  # int16 count meaning NaN
Q_MAX = 32767
UNKNOWN = 255
ALL_FIELDS = ("z_m", "zdot_m_s", "alpha_cmd_deg", "gamma_deg", "sigma_m_s2", "d_hat_n_s")
LAYOUTS: dict[int, tuple[str, ...]] = {1: ALL_FIELDS, 2: ALL_FIELDS[:4]}
DEFAULT_SCALES: dict[str, float] = {"z_m": 1e-4, "zdot_m_s": 2e-5, "alpha_cmd_deg": 2e-3,
                                    "gamma_deg": 2e-3, "sigma_m_s2": 1e-4, "d_hat_n_s": 2e-5}
NO_HASH = b"\0" * PARAM_HASH_SIZE
assert HEADER_SIZE == 64


def capacity(layout: int) -> int:
    """Records that fit the 2048-byte image with this layout (165 or 248)."""
    return (IMAGE_SIZE - HEADER_SIZE) // (2 * len(LAYOUTS[layout]))


Scale = tuple[int, int]  # (mantissa m, exponent e): one count is m * 10**e


def lsb_value(scale: Scale) -> float:
    """m * 10**e as a float (division by an exact power of ten when e < 0)."""
    m, e = scale
    return m / 10.0 ** (-e) if e < 0 else m * 10.0 ** e


def to_scale(lsb: object) -> Scale:
    """A positive LSB (float, or an (m, e) pair) as the (m, e) pair with the smallest
    mantissa that represents it exactly (1e-4 -> (1, -4), 0.0015 -> (15, -4))."""
    if isinstance(lsb, tuple):
        if (len(lsb) == 2 and all(isinstance(x, int) and not isinstance(x, bool) for x in lsb)
                and 1 <= lsb[0] <= 65535 and -128 <= lsb[1] <= 127):
            return (int(lsb[0]), int(lsb[1]))
        raise EncodeError(FORMAT, f"scale {lsb!r}: need (m, e) with 1 <= m <= 65535, "
                          "-128 <= e <= 127")
    try:
        x = float(lsb)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        x = math.nan
    if math.isfinite(x) and x > 0:
        for e in range(30, -31, -1):
            m = round(x / lsb_value((1, e)))
            if 1 <= m <= 65535 and abs(lsb_value((m, e)) - x) <= 1e-12 * x:
                return (m, e)
    raise EncodeError(FORMAT, f"scale {lsb!r} is not m * 10**e with 1 <= m <= 65535")


@dataclass(frozen=True, slots=True, eq=False)
class V2Log:
    """A decoded v2 image. ``counts`` is (n, k) read-only int16 in layout order,
    ``scales`` the LSB of each field as (m, e) pairs (floats are converted)."""

    layout: int
    counts: np.ndarray
    scales: tuple[Scale, ...]
    period_ms: int = PERIOD_MS
    dive_start_unix_s: int = 0
    dive_start_ms: int = 0
    param_hash: bytes = NO_HASH
    controller: int = UNKNOWN
    profile: int = UNKNOWN

    def __post_init__(self) -> None:
        if self.layout not in LAYOUTS:
            raise EncodeError(FORMAT, f"unknown layout {self.layout!r}")
        k = len(LAYOUTS[self.layout])
        c = np.asarray(self.counts)
        if c.ndim != 2 or c.shape[1] != k or c.shape[0] > capacity(self.layout):
            raise EncodeError(FORMAT, f"counts must be (n <= {capacity(self.layout)}, {k}), "
                              f"got {c.shape}")
        if c.size and (c.min() < MISSING or c.max() > Q_MAX):
            raise EncodeError(FORMAT, "counts must fit int16")
        object.__setattr__(self, "counts", frozen(c, np.int16))
        if len(self.scales) != k:
            raise EncodeError(FORMAT, f"need {k} scales, got {len(self.scales)}")
        object.__setattr__(self, "scales", tuple(to_scale(x) for x in self.scales))
        check_uint(FORMAT, "period_ms", self.period_ms, 16)
        if self.period_ms == 0:
            raise EncodeError(FORMAT, "period_ms must be > 0")
        check_uint(FORMAT, "dive_start_unix_s", self.dive_start_unix_s, 32)
        check_uint(FORMAT, "dive_start_ms", self.dive_start_ms, 32)
        check_uint(FORMAT, "controller", self.controller, 8)
        check_uint(FORMAT, "profile", self.profile, 8)
        if not isinstance(self.param_hash, bytes) or len(self.param_hash) != PARAM_HASH_SIZE:
            raise EncodeError(FORMAT, f"param_hash must be {PARAM_HASH_SIZE} bytes")

    def _key(self) -> tuple:
        return (self.layout, self.scales, self.period_ms, self.dive_start_unix_s,
                self.dive_start_ms, self.param_hash, self.controller, self.profile)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, V2Log) and self._key() == other._key()
                and same_array(self.counts, other.counts))

    __hash__ = None  # type: ignore[assignment]

    @property
    def fields(self) -> tuple[str, ...]:
        return LAYOUTS[self.layout]

    @property
    def n_records(self) -> int:
        return int(self.counts.shape[0])

    def values(self) -> np.ndarray:
        """(n, k) float64 values in the fields' units; NaN where not available."""
        m = np.array([x[0] for x in self.scales], dtype=np.float64)
        e = np.array([x[1] for x in self.scales])
        c = self.counts.astype(np.float64) * m
        v = np.where(e < 0, c / 10.0 ** np.abs(e).astype(np.float64),
                     c * 10.0 ** np.maximum(e, 0).astype(np.float64))
        v[self.counts == MISSING] = np.nan
        return v


def quantise(name: str, values: np.ndarray, scale: float, clip: bool) -> np.ndarray:
    """round(values / scale) as int16 counts; NaN -> MISSING; out of range is an error
    (or saturates to +-32767 with ``clip``)."""
    with np.errstate(invalid="ignore", over="ignore"):
        q = np.rint(values / scale)
    nan = np.isnan(values)
    over = ~nan & (np.abs(q) > Q_MAX)
    if np.any(over) and not clip:
        bad = float(values[over][0])
        raise EncodeError(FORMAT, f"{name} = {bad!r} is outside +-{Q_MAX * scale:g} "
                          f"(LSB {scale:g}); choose a larger scale or clip")
    q = np.clip(np.where(nan, 0, q), -Q_MAX, Q_MAX).astype(np.int16)
    q[nan] = MISSING
    return q


def from_values(z_m: npt.ArrayLike, zdot_m_s: npt.ArrayLike, alpha_cmd_deg: npt.ArrayLike,
                gamma_deg: npt.ArrayLike, sigma_m_s2: npt.ArrayLike | None = None,
                d_hat_n_s: npt.ArrayLike | None = None, *,
                scales: Mapping[str, float] | None = None, period_ms: int = PERIOD_MS,
                dive_start_unix_s: int = 0, dive_start_ms: int = 0,
                params: Mapping[str, float] | None = None, controller: int = UNKNOWN,
                profile: int = UNKNOWN, clip: bool = False) -> V2Log:
    """Quantise per-record values (shape (n,)) into a log. Layout 1 when sigma or d_hat
    is given (the other then NaN), else layout 2. ``params`` fills the snapshot hash."""
    z = as_column(FORMAT, "z_m", z_m)
    n = z.shape[0]
    extra = (sigma_m_s2, d_hat_n_s)
    layout = 2 if all(e is None for e in extra) else 1
    given: list[npt.ArrayLike] = [z_m, zdot_m_s, alpha_cmd_deg, gamma_deg]
    if layout == 1:
        given += [np.full(n, np.nan) if e is None else e for e in extra]
    if n > capacity(layout):
        raise EncodeError(FORMAT, f"{n} records, at most {capacity(layout)} fit layout {layout}")
    sc = dict(DEFAULT_SCALES)
    sc.update(scales or {})
    fields = LAYOUTS[layout]
    lsb = [to_scale(sc[f]) for f in fields]
    cols = [quantise(f, as_column(FORMAT, f, v, n), lsb_value(s), clip)
            for f, v, s in zip(fields, given, lsb, strict=True)]
    counts = np.stack(cols, axis=1) if n else np.empty((0, len(fields)), np.int16)
    phash = NO_HASH if params is None else param_hash(params)
    return V2Log(layout, counts, tuple(lsb), period_ms, dive_start_unix_s, dive_start_ms,
                 phash, controller, profile)


def from_frame(frame: pd.DataFrame, **kw: object) -> V2Log:
    """:func:`from_values` over a 2 Hz frame; sigma/d_hat are used when present."""
    missing = [c for c in ALL_FIELDS[:4] if c not in frame.columns]
    if missing:
        raise EncodeError(FORMAT, f"frame lacks columns {missing}")
    cols = [frame[c].to_numpy() if c in frame.columns else None for c in ALL_FIELDS]
    return from_values(*cols, **kw)  # type: ignore[arg-type]


def encode(log: V2Log) -> bytes:
    """The 2048-byte image with its CRC-32."""
    if not isinstance(log, V2Log):
        raise EncodeError(FORMAT, f"expected V2Log, got {type(log).__name__}")
    pad = [(0, 0)] * (6 - len(log.scales))
    mant = [m for m, _ in list(log.scales) + pad]
    expo = [e for _, e in list(log.scales) + pad]
    head = HEADER.pack(MAGIC, VERSION, log.layout, HEADER_SIZE, log.period_ms, log.n_records,
                       log.dive_start_unix_s, log.dive_start_ms, log.param_hash, *mant, *expo,
                       log.controller, log.profile, b"\0" * 12, 0)
    body = log.counts.astype("<i2").tobytes()
    image = bytearray(head + body + b"\0" * (IMAGE_SIZE - HEADER_SIZE - len(body)))
    struct.pack_into("<I", image, CRC_OFFSET,
                     crc32_without(bytes(image), CRC_OFFSET, CRC_OFFSET + 4))
    return bytes(image)


def decode(data: bytes) -> V2Log:
    """Decode and check an image; every problem is a :class:`DecodeError` with its offset."""
    data = as_bytes(FORMAT, data)
    if len(data) != IMAGE_SIZE:
        raise DecodeError(FORMAT, min(len(data), IMAGE_SIZE),
                          f"image is {len(data)} bytes, expected {IMAGE_SIZE}")
    if data.count(0xFF) == IMAGE_SIZE:
        raise DecodeError(FORMAT, 0, "erased EEPROM (all 0xFF): no log")
    (magic, version, layout, hsize, period_ms, n, start_unix, start_ms, phash, *rest
     ) = unpack(FORMAT, HEADER, data)
    mant, expo, (controller, profile, _reserved, crc) = rest[:6], rest[6:12], rest[12:]
    if magic != MAGIC:
        raise DecodeError(FORMAT, 0, f"bad magic {magic!r}, expected {MAGIC!r}")
    if version != VERSION:
        raise DecodeError(FORMAT, 4, f"unsupported format version {version}")
    computed = crc32_without(data, CRC_OFFSET, CRC_OFFSET + 4)
    if computed != crc:
        raise DecodeError(FORMAT, CRC_OFFSET,
                          f"CRC-32 mismatch: stored {crc:08x}, computed {computed:08x}")
    if layout not in LAYOUTS:
        raise DecodeError(FORMAT, 5, f"unknown record layout {layout}")
    if hsize != HEADER_SIZE:
        raise DecodeError(FORMAT, 6, f"header size {hsize}, expected {HEADER_SIZE}")
    if period_ms == 0:
        raise DecodeError(FORMAT, 8, "sample period is 0")
    if n > capacity(layout):
        raise DecodeError(FORMAT, 10, f"record count {n} exceeds capacity "
                          f"{capacity(layout)} of layout {layout}")
    k = len(LAYOUTS[layout])
    for i in range(k):
        if mant[i] == 0:
            raise DecodeError(FORMAT, MANTISSA_OFFSET + 2 * i,
                              f"LSB mantissa of {LAYOUTS[layout][i]} is 0")
    scales = tuple(zip(mant[:k], expo[:k], strict=True))
    counts = np.frombuffer(data, dtype="<i2", count=n * k, offset=HEADER_SIZE).reshape(n, k)
    return V2Log(layout, counts, scales, period_ms, start_unix, start_ms, phash,
                 controller, profile)


def to_frame(log: V2Log) -> pd.DataFrame:
    """2 Hz frame ``t_s, z_m, zdot_m_s, alpha_cmd_deg, gamma_deg`` (+ ``sigma_m_s2,
    d_hat_n_s`` in layout 1); t_s = i * period from the start of the dive."""
    v = log.values()
    cols = {"t_s": np.arange(log.n_records, dtype=np.float64) * (log.period_ms / 1000.0)}
    cols.update({name: v[:, i] for i, name in enumerate(log.fields)})
    return pd.DataFrame(cols)
