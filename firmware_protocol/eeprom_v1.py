"""EEPROM v1: the published firmware's 2 Hz log, a 2048-byte image (SPEC.md "Log formats").

128 records of 16 bytes, no header, no checksum. A record is ``(z, zdot, alpha, gamma)``,
each value multiplied by 10 000, truncated toward zero and stored as a big-endian
int32 (units m, m/s, the sketch's commanded-angle "degrees", degrees).

Erased tail: a fresh EEPROM reads 0xFF. The firmware writes all 128 records at once
when its RAM array is full, front to back, so an image from an aborted dive or an
interrupted write holds a written prefix followed by 0xFF. :func:`decode` drops the
trailing records whose 16 bytes are all 0xFF and keeps everything before them. A
written record can never be all 0xFF at the end of a log: its four values would all be
-0.0001, and gamma = count * 0.01171875 - 57.5 never truncates to -0.0001. An all-0xFF
record followed by written data is kept as data (values -0.0001). A write torn over an
*older* image leaves that image's tail, which v1 (no checksum) cannot detect.

Plausibility (:func:`check_plausible`): v1 has no header or checksum, so any 2048 bytes
decode. An image is judged by what the board can produce (:mod:`firmware_protocol.board`):
|z| within the MS5803-01BA's 1300 mbar full scale (13 m at the sketch's 1 cm/mbar),
|zdot| <= the observer's rho (10 m/s), |alpha| <= 57.5 deg (clipped), gamma on the step
grid ``trunc((count * 0.01171875 - 57.5) * 10 000)`` with 0 <= count <= 9814, and
consecutive depths at most ``period * (max |zdot| + 1 m/s)`` apart (the sketch's zdot is
25 % low and lags by tau = 0.2 s; 1 m/s is five times the agent's terminal speed).

Timing: the sketch counts loops and stores a record on every 20th, so record i holds
the values of loop 20 i + 19 (t = 0.475 + 0.5 i s; the same loop as RAM sample
20 i + 19). :func:`to_frame` uses t_s = t0_s + i * period_s with t0_s = 0 unless told
(pass ``FIRST_RECORD_T_S`` for the sketch's timing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pandas as pd

from firmware_protocol import board
from firmware_protocol._layout import as_bytes, as_column, frozen, same_array
from firmware_protocol.errors import DecodeError, EncodeError, ImplausibleError

FORMAT = "eeprom-v1"
IMAGE_SIZE = 2048
RECORD_SIZE = 16
N_RECORDS = 128
SCALE = 10_000  # stored count = trunc(value * SCALE)
PERIOD_S = 0.5  # every 20th 25 ms loop
FIRST_RECORD_T_S = 19 * 0.025  # the sketch's first record is loop 19
FIELDS = ("z_m", "zdot_m_s", "alpha_cmd_deg", "gamma_deg")
DTYPE = np.dtype(">i4")
_I32_MIN, _I32_MAX = -(2**31), 2**31 - 1
Z_MAX_M = board.SENSOR_MAX_MBAR * board.DEPTH_PER_MBAR_M  # 13 m either way of p0
ZDOT_MAX_M_S = board.SKETCH_OBS_RHO
ZDOT_SLACK_M_S = 1.0  # how far a record's depth step may exceed what its zdot explains


@dataclass(frozen=True, slots=True, eq=False)
class V1Log:
    """A decoded v1 image: ``counts`` is an (n, 4) read-only int32 array, n <= 128,
    columns z, zdot, alpha, gamma in units of 1e-4 (m, m/s, deg, deg)."""

    counts: np.ndarray

    def __post_init__(self) -> None:
        c = np.asarray(self.counts)
        if c.ndim != 2 or c.shape[1] != 4 or c.shape[0] > N_RECORDS:
            raise EncodeError(FORMAT, f"counts must be (n <= {N_RECORDS}, 4), got {c.shape}")
        if c.size and (c.min() < _I32_MIN or c.max() > _I32_MAX):
            raise EncodeError(FORMAT, "counts must fit int32")
        object.__setattr__(self, "counts", frozen(c, np.int32))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, V1Log) and same_array(self.counts, other.counts)

    __hash__ = None  # type: ignore[assignment]

    @property
    def n_records(self) -> int:
        return int(self.counts.shape[0])

    @property
    def complete(self) -> bool:
        """True when all 128 records were written (the firmware's normal end of dive)."""
        return self.n_records == N_RECORDS

    def values(self) -> np.ndarray:
        """(n, 4) float64 values in SI / degrees: counts / 10 000."""
        return self.counts.astype(np.float64) / SCALE


def truncate(values: npt.ArrayLike) -> np.ndarray:
    """The firmware's ``(int32)(value * 10000)``: truncation toward zero, in double.

    Pass float32 values to mimic the sketch's ``float`` variables (widening is exact).
    Raises :class:`EncodeError` for NaN or values outside int32."""
    v = np.asarray(values, dtype=np.float64) * SCALE
    if not np.all(np.isfinite(v)):
        raise EncodeError(FORMAT, "values must be finite")
    t = np.trunc(v)
    if t.size and (t.min() < _I32_MIN or t.max() > _I32_MAX):
        raise EncodeError(FORMAT, f"values must lie within +-{_I32_MAX / SCALE:g}")
    return t.astype(np.int32)


def from_values(z_m: npt.ArrayLike, zdot_m_s: npt.ArrayLike, alpha_cmd_deg: npt.ArrayLike,
                gamma_deg: npt.ArrayLike) -> V1Log:
    """Build the log the firmware would store from per-record values (each shape (n,))."""
    z = as_column(FORMAT, "z_m", z_m)
    cols = [z] + [as_column(FORMAT, name, v, z.shape[0]) for name, v in
                  zip(FIELDS[1:], (zdot_m_s, alpha_cmd_deg, gamma_deg), strict=True)]
    if z.shape[0] > N_RECORDS:
        raise EncodeError(FORMAT, f"{z.shape[0]} records, at most {N_RECORDS} fit")
    return V1Log(truncate(np.stack(cols, axis=1)).reshape(-1, 4))


def from_frame(frame: pd.DataFrame) -> V1Log:
    """:func:`from_values` over a 2 Hz frame's columns (extra columns are ignored)."""
    missing = [c for c in FIELDS if c not in frame.columns]
    if missing:
        raise EncodeError(FORMAT, f"frame lacks columns {missing}")
    return from_values(*(frame[c].to_numpy() for c in FIELDS))


def encode(log: V1Log) -> bytes:
    """The 2048-byte image: records front to back, unwritten records 0xFF."""
    if not isinstance(log, V1Log):
        raise EncodeError(FORMAT, f"expected V1Log, got {type(log).__name__}")
    if log.n_records and np.all(log.counts[-1] == -1):
        raise EncodeError(FORMAT, f"record {log.n_records - 1} is all -1: it would read "
                          "back as erased EEPROM")
    body = log.counts.astype(DTYPE).tobytes()
    return body + b"\xff" * (IMAGE_SIZE - len(body))


def decode(data: bytes) -> V1Log:
    """Decode a 2048-byte image; trailing all-0xFF records are the erased tail."""
    data = as_bytes(FORMAT, data)
    if len(data) != IMAGE_SIZE:
        raise DecodeError(FORMAT, min(len(data), IMAGE_SIZE),
                          f"image is {len(data)} bytes, expected {IMAGE_SIZE}")
    raw = np.frombuffer(data, dtype=np.uint8).reshape(N_RECORDS, RECORD_SIZE)
    written = np.flatnonzero(~np.all(raw == 0xFF, axis=1))
    n = int(written[-1]) + 1 if written.size else 0
    counts = np.frombuffer(data, dtype=DTYPE, count=4 * n).reshape(n, 4)
    return V1Log(counts)


def gamma_grid_counts(gamma_counts: npt.ArrayLike) -> np.ndarray:
    """For stored gamma values (units of 1e-4 deg), the step count each is, or -1 where
    no count ``0 .. MAX_COUNT`` stores that value. Exact: ``count * 3/256 - 57.5`` and its
    product with 10 000 are exact in binary floating point (float32 or double)."""
    s = np.asarray(gamma_counts, dtype=np.int64)
    count = np.rint((s / SCALE + board.ALPHA_MAX_DEG) / board.STEP_DEG).astype(np.int64)
    stored = np.trunc((count * board.STEP_DEG - board.ALPHA_MAX_DEG) * SCALE).astype(np.int64)
    ok = (stored == s) & (count >= 0) & (count <= board.MAX_COUNT)
    return np.where(ok, count, -1)


def check_plausible(log: V1Log, period_s: float = PERIOD_S) -> None:
    """Raise :class:`ImplausibleError` (naming the first bad record and its byte) unless
    every record holds values the board can produce (module doc, "Plausibility")."""
    if log.n_records == 0:
        return
    v = log.values()
    z, zdot, alpha = v[:, 0], v[:, 1], v[:, 2]

    def refuse(i: int, field: int, what: str) -> None:
        raise ImplausibleError(FORMAT, i * RECORD_SIZE + 4 * field,
                               f"record {i}: {what}: not a log of the published firmware")

    for field, vals, limit, name, unit, why in (
            (0, z, Z_MAX_M, "z", "m", "beyond the MS5803-01BA's 1300 mbar"),
            (1, zdot, ZDOT_MAX_M_S, "zdot", "m/s", "faster than the observer reports"),
            (2, alpha, board.ALPHA_MAX_DEG, "alpha", "deg", "beyond the clip")):
        bad = np.flatnonzero(np.abs(vals) > limit)
        if bad.size:
            i = int(bad[0])
            refuse(i, field, f"{name} = {vals[i]:.4f} {unit} is {why} "
                   f"(|{name}| <= {limit:g} {unit})")
    off = np.flatnonzero(gamma_grid_counts(log.counts[:, 3]) < 0)
    if off.size:
        i = int(off[0])
        refuse(i, 3, f"gamma = {v[i, 3]:.4f} deg is no step of the gear "
               f"(count * {board.STEP_DEG} - {board.ALPHA_MAX_DEG:g}, count 0 .. "
               f"{board.MAX_COUNT})")
    step = np.abs(np.diff(z))
    allowed_m = period_s * (np.maximum(np.abs(zdot[:-1]), np.abs(zdot[1:])) + ZDOT_SLACK_M_S)
    jumps = np.flatnonzero(step > allowed_m + 1.0 / SCALE)
    if jumps.size:
        i = int(jumps[0])
        refuse(i + 1, 0, f"depth jumps {step[i]:.4f} m in {period_s:g} s while zdot says at "
               f"most {allowed_m[i] - period_s * ZDOT_SLACK_M_S:.4f} m")


def to_frame(log: V1Log, period_s: float = PERIOD_S, t0_s: float = 0.0) -> pd.DataFrame:
    """2 Hz frame ``t_s, z_m, zdot_m_s, alpha_cmd_deg, gamma_deg``;
    t_s = t0_s + i * period_s (see the module doc for the sketch's t0_s = 0.475 s)."""
    v = log.values()
    cols = {"t_s": t0_s + np.arange(log.n_records, dtype=np.float64) * period_s}
    cols.update({name: v[:, i] for i, name in enumerate(FIELDS)})
    return pd.DataFrame(cols)
