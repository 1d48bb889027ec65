"""MEAS MS5803-01BA pressure sensor model: PROM CRC-4, compensation and its inverse, noise.

Pure functions over numpy arrays (any shape; the batch simulator passes (N,) per step).
Pressures are Pa (``pressure_pa``) inside; the datasheet's 0.01 mbar unit is exactly
1 Pa, so compensated P needs no conversion. Temperatures are degrees Celsius.

Datasheet arithmetic (physics-notes.md "Pressure sensor"), integers throughout, with
every division by a power of two done as an arithmetic right shift (floor):

    dT   = D2 - C5 * 2**8                TEMP = 2000 + dT * C6 / 2**23   [0.01 degC]
    OFF  = C2 * 2**16 + C4 * dT / 2**7   SENS = C1 * 2**15 + C3 * dT / 2**8
    P    = (D1 * SENS / 2**21 - OFF) / 2**15                             [0.01 mbar = Pa]

Second order: TEMP < 2000: T2 = dT**2 / 2**31, OFF2 = 3 (TEMP-2000)**2,
SENS2 = 7 (TEMP-2000)**2 / 8, and below -1500 also SENS2 += 2 (TEMP+1500)**2;
TEMP > 4500: SENS2 -= (TEMP-4500)**2 / 8. Then TEMP -= T2, OFF -= OFF2, SENS -= SENS2.

The inverse (:func:`counts`) solves these equations exactly for real D2 and D1 (the
second-order temperature is a quadratic in dT) aimed at the middle of the output
step, then rounds to integer counts, so ``compensate(counts(p, t))`` gives p and t
rounded to 1 Pa and 0.01 degC (one D1 count is about 0.02 Pa).

:func:`compensate_sketch` is the published sketch's own version (double precision, with
its second-order branch quirks) for a firmware emulation that must match it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from ada_ground.errors import SensorError

PROM_DEFAULT: tuple[int, ...] = (0x0000, 46372, 43981, 29059, 27842, 31553, 28165, 0x0A35)
OSRS = (256, 512, 1024, 2048, 4096)
NOISE_RMS_MBAR = {256: 0.065, 512: 0.042, 1024: 0.027, 2048: 0.018, 4096: 0.012}
NOISE_RMS_PA = {osr: v * 100.0 for osr, v in NOISE_RMS_MBAR.items()}
TEMP_NOISE_RMS_C = {256: 0.012, 512: 0.008, 1024: 0.005, 2048: 0.003, 4096: 0.002}  # MS5611
CONVERSION_TIME_S = {256: 0.60e-3, 512: 1.17e-3, 1024: 2.28e-3, 2048: 4.54e-3,
                     4096: 9.04e-3}  # max, D1 and D2 each
ADC_MAX = (1 << 24) - 1
MBAR_PA = 100.0


def pa_to_mbar(pa: npt.ArrayLike) -> np.ndarray:
    """Datasheet boundary: Pa -> mbar."""
    return np.asarray(pa, dtype=np.float64) / MBAR_PA


def crc4(prom: Sequence[int]) -> int:
    """AN520 CRC-4 of the 8 PROM words (word 7's low byte is treated as 0)."""
    words = [int(w) & 0xFFFF for w in prom]
    if len(words) != 8:
        raise SensorError(f"PROM has {len(words)} words, expected 8")
    words[7] &= 0xFF00
    rem = 0
    for i in range(16):
        word = words[i >> 1]
        rem ^= (word & 0x00FF) if i & 1 else (word >> 8)
        for _ in range(8):
            rem = ((rem << 1) ^ 0x3000) if rem & 0x8000 else (rem << 1)
            rem &= 0xFFFF
    return (rem >> 12) & 0xF


def with_crc(prom: Sequence[int]) -> tuple[int, ...]:
    """``prom`` with its CRC nibble (word 7, bits 0..3) set."""
    words = [int(w) for w in prom]
    if len(words) != 8:
        raise SensorError(f"PROM has {len(words)} words, expected 8")
    words[7] = (words[7] & 0xFFF0) | crc4(words)
    return tuple(words)


@lru_cache(maxsize=64)
def _checked(prom: tuple[int, ...]) -> tuple[int, ...]:
    if len(prom) != 8 or any(not 0 <= w <= 0xFFFF for w in prom):
        raise SensorError(f"PROM must be 8 words of 16 bits, got {prom!r}")
    stored, computed = prom[7] & 0xF, crc4(prom)
    if stored != computed:
        raise SensorError(f"PROM CRC-4 mismatch: stored {stored:x}, computed {computed:x}")
    if not all(prom[1:7]):
        raise SensorError(f"PROM coefficients C1..C6 must be non-zero, got {prom[1:7]!r}")
    return prom


def check_prom(prom: Sequence[int]) -> tuple[int, ...]:
    """The PROM as a tuple if its shape, range and CRC-4 are right, else SensorError."""
    try:
        return _checked(tuple(int(w) for w in prom))
    except (TypeError, ValueError):
        raise SensorError(f"PROM must be 8 integers, got {prom!r}") from None


def _counts_array(name: str, v: npt.ArrayLike) -> np.ndarray:
    a = np.asarray(v)
    if a.dtype.kind not in "iu" or (a.size and (a.min() < 0 or a.max() > ADC_MAX)):
        raise SensorError(f"{name} must be integer counts in 0..{ADC_MAX}")
    return a.astype(np.int64)


def _terms(d2: np.ndarray, c: tuple[int, ...], second_order: bool
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(dT, TEMP, OFF, SENS) after compensation, int64, from D2 counts."""
    dt = d2 - (c[5] << 8)
    temp = 2000 + ((dt * c[6]) >> 23)
    off = (c[2] << 16) + ((c[4] * dt) >> 7)
    sens = (c[1] << 15) + ((c[3] * dt) >> 8)
    if second_order:
        cold = temp < 2000
        d = (temp - 2000) ** 2
        t2 = np.where(cold, (dt * dt) >> 31, 0)
        off2 = np.where(cold, 3 * d, 0)
        sens2 = np.where(cold, (7 * d) >> 3, 0)
        sens2 = sens2 + np.where(temp < -1500, 2 * (temp + 1500) ** 2, 0)
        sens2 = sens2 - np.where(temp > 4500, ((temp - 4500) ** 2) >> 3, 0)
        temp, off, sens = temp - t2, off - off2, sens - sens2
    return dt, temp, off, sens


def compensate(d1: npt.ArrayLike, d2: npt.ArrayLike, prom: Sequence[int] = PROM_DEFAULT,
               *, second_order: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Raw counts -> (pressure_pa, temp_c), float64 arrays (values are whole Pa and
    hundredths of a degree), as the firmware computes them."""
    c = check_prom(prom)
    d1a, d2a = np.broadcast_arrays(_counts_array("D1", d1), _counts_array("D2", d2))
    _, temp, off, sens = _terms(d2a, c, second_order)
    p = (((d1a * sens) >> 21) - off) >> 15
    return p.astype(np.float64), temp.astype(np.float64) / 100.0


def compensate_sketch(d1: npt.ArrayLike, d2: npt.ArrayLike,
                      prom: Sequence[int] = PROM_DEFAULT) -> tuple[np.ndarray, np.ndarray]:
    """Counts -> (pressure_pa, temp_c) as the published sketch computes them: the same
    formulas in double precision (no integer steps) with its second-order branches as
    written there: second order when T <= 20 degC; the extra cold term
    2 (100 T + 1500)**2 already below +15 degC (datasheet: -15 degC); above 45 degC
    SENS2 -= (T - 4500)**2 / 8 with T in degC; T2 (hundredths) subtracted from T in
    degC. Only P matters to the depth loop; it runs at OSR 256."""
    c = check_prom(prom)
    d1a, d2a = np.broadcast_arrays(_counts_array("D1", d1).astype(np.float64),
                                   _counts_array("D2", d2).astype(np.float64))
    dt = d2a - c[5] * 2.0**8
    off = c[2] * 2.0**16 + dt * c[4] / 2.0**7
    sens = c[1] * 2.0**15 + dt * c[3] / 2.0**8
    t = (2000.0 + dt * c[6] / 2.0**23) / 100.0
    warm = t > 20.0
    d = (100.0 * t - 2000.0) ** 2
    t2 = np.where(warm, 0.0, dt**2 / 2.0**31)
    off2 = np.where(warm, 0.0, 3.0 * d)
    sens2 = np.where(warm, np.where(t > 45.0, -((t - 4500.0) ** 2) / 8.0, 0.0),
                     7.0 * d / 8.0 + np.where(t < 15.0, 2.0 * (100.0 * t + 1500.0) ** 2, 0.0))
    p_mbar = ((d1a * (sens - sens2) / 2.0**21 - (off - off2)) / 2.0**15) / 100.0
    return p_mbar * MBAR_PA, t - t2


def counts(pressure_pa: npt.ArrayLike, temp_c: npt.ArrayLike,
           prom: Sequence[int] = PROM_DEFAULT, *, second_order: bool = True
           ) -> tuple[np.ndarray, np.ndarray]:
    """(pressure_pa, temp_c) -> integer (D1, D2) counts, clipped to the 24-bit ADC."""
    c = check_prom(prom)
    p, t = np.broadcast_arrays(np.asarray(pressure_pa, dtype=np.float64),
                               np.asarray(temp_c, dtype=np.float64))
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(t))):
        raise SensorError("pressure_pa and temp_c must be finite")
    a = c[6] / 2.0**23  # TEMP per dT count
    t100 = t * 100.0 + 0.5  # aim at the middle of the 0.01 degC step
    dt_warm = (t100 - 2000.0) / a
    disc = a * a + 4.0 * np.maximum(2000.0 - t100, 0.0) / 2.0**31
    dt_cold = 2.0**30 * (a - np.sqrt(disc))
    dt = dt_warm if not second_order else np.where(t100 < 2000.0, dt_cold, dt_warm)
    d2 = np.clip(np.rint((c[5] << 8) + dt), 0, ADC_MAX).astype(np.int64)
    _, _, off, sens = _terms(d2, c, second_order)
    sens_f = np.maximum(sens.astype(np.float64), 1.0)
    d1_real = ((p + 0.5) * 2.0**15 + off.astype(np.float64)) * 2.0**21 / sens_f
    d1 = np.clip(np.rint(d1_real), 0, ADC_MAX).astype(np.int64)
    return d1, d2


def quantise_pressure_pa(pressure_pa: npt.ArrayLike) -> np.ndarray:
    """The compensated output step: the nearest whole Pa (0.01 mbar)."""
    return np.floor(np.asarray(pressure_pa, dtype=np.float64) + 0.5)


def _osr(osr: int) -> int:
    if osr not in NOISE_RMS_PA:
        raise SensorError(f"oversampling ratio {osr!r} is not one of "
                          f"{', '.join(map(str, OSRS))}")
    return int(osr)


def noise_rms_pa(osr: int) -> float:
    """RMS pressure noise [Pa] at oversampling ratio ``osr``."""
    return NOISE_RMS_PA[_osr(osr)]


def temp_noise_rms_c(osr: int) -> float:
    """RMS temperature noise [degC] at ``osr`` (MS5611-family figures)."""
    return TEMP_NOISE_RMS_C[_osr(osr)]


def conversion_time_s(osr: int) -> float:
    """Maximum time of one D1 or D2 conversion [s] at ``osr``."""
    return CONVERSION_TIME_S[_osr(osr)]


@dataclass(frozen=True, slots=True)
class Reading:
    """One sensor read: the raw counts and what the firmware computes from them."""

    d1: np.ndarray
    d2: np.ndarray
    pressure_pa: np.ndarray
    temp_c: np.ndarray


def read(pressure_pa: npt.ArrayLike, temp_c: npt.ArrayLike, osr: int,
         rng: np.random.Generator, prom: Sequence[int] = PROM_DEFAULT, *,
         second_order: bool = True) -> Reading:
    """A noisy read of the true (pressure_pa, temp_c) through the raw D1/D2 path."""
    p = np.asarray(pressure_pa, dtype=np.float64)
    t = np.asarray(temp_c, dtype=np.float64)
    shape = np.broadcast_shapes(p.shape, t.shape)
    p_noisy = p + noise_rms_pa(osr) * rng.standard_normal(shape)
    t_noisy = t + temp_noise_rms_c(osr) * rng.standard_normal(shape)
    d1, d2 = counts(p_noisy, t_noisy, prom, second_order=second_order)
    p_out, t_out = compensate(d1, d2, prom, second_order=second_order)
    return Reading(d1, d2, p_out, t_out)
