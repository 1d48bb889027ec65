"""Motion on waves (paper §IV-D): vertical amplitude and period; the orbit from a truth file.

The logged depth comes from pressure: on an isobar it stays nearly constant while the
body moves on the particle orbit. So the period is the strongest mode above ``FMIN_HZ``
of the true depth where a simulator ``truth.parquet`` gives it (else of the logged
depth), in the amplitude spectrum of :mod:`analysis.spectrum`, after dropping the first
``SKIP_S`` seconds of descent; amplitudes at that frequency are least-squares sinusoid
fits (with offset and linear drift): vertical (true, else logged depth), logged
(pressure) depth, and horizontal ``x_m`` from the truth file, whose fitted slope is the
drift (Stokes drift, the paper's "slight drift").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.signal import detrend

from analysis.spectrum import amplitude_spectrum
from analysis.trajectory import sample_interval_s, uniform

FMIN_HZ = 0.2  # waves of 0.5–5 s period; below this is the dive itself
SKIP_S = 15.0
X_COLUMNS = ("x_m", "x_true_m", "x")
Z_COLUMNS = ("z_m", "z_true_m", "z")


@dataclass(frozen=True)
class WaveMotion:
    """Amplitudes [m] and period [s] of the motion; horizontal only with a truth file."""

    vertical_amplitude_m: float
    vertical_period_s: float
    pressure_depth_amplitude_m: float
    horizontal_amplitude_m: float
    drift_m_s: float
    from_truth: bool


def _mode(t: np.ndarray, x: np.ndarray, fmin_hz: float) -> tuple[float, float]:
    fs = 1.0 / sample_interval_s(t)
    s = amplitude_spectrum(detrend(x), fs, max_peaks=20)
    peaks = [p for p in s.peaks if p.freq_hz >= fmin_hz]
    if not peaks:
        return math.nan, math.nan
    return peaks[0].freq_hz, peaks[0].amplitude


def _amplitude_at(t: np.ndarray, x: np.ndarray, f_hz: float) -> float:
    """Amplitude of the sinusoid of frequency ``f_hz`` in ``x`` by least squares."""
    m = np.column_stack([np.sin(2 * np.pi * f_hz * t), np.cos(2 * np.pi * f_hz * t),
                         np.ones_like(t), t])
    coef, *_ = np.linalg.lstsq(m, x, rcond=None)
    return float(np.hypot(coef[0], coef[1]))


def _tail(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    keep = t >= t[0] + SKIP_S if t[-1] - t[0] > 2 * SKIP_S else np.ones_like(t, bool)
    return t[keep], x[keep]


def _column(frame: pd.DataFrame, names: tuple[str, ...]) -> np.ndarray | None:
    for n in names:
        if n in frame.columns:
            return frame[n].to_numpy(dtype=float)
    return None


def wave_motion(t_s: np.ndarray, z_m: np.ndarray, truth: pd.DataFrame | None = None,
                fmin_hz: float = FMIN_HZ) -> WaveMotion | None:
    """Vertical (and, with ``truth``, horizontal) motion; None without a mode above fmin."""
    t, z = _tail(*uniform(t_s, z_m, "depth"))
    tt = xt = zt = None
    if truth is not None and "t_s" in truth.columns and len(truth) > 16:
        t_truth = truth["t_s"].to_numpy(dtype=float)
        x, zz = _column(truth, X_COLUMNS), _column(truth, Z_COLUMNS)
        if zz is not None:
            tt, zt = _tail(*uniform(t_truth, zz, "truth z"))
        if x is not None:
            tx, xt = _tail(*uniform(t_truth, x, "truth x"))
            tt = tx if tt is None else tt
    f, _ = _mode(tt, zt, fmin_hz) if zt is not None else _mode(t, z, fmin_hz)
    if not np.isfinite(f):
        return None
    a_p = _amplitude_at(t, z, f)
    a_z = _amplitude_at(tt, zt, f) if zt is not None else a_p
    a_x, drift = math.nan, math.nan
    if xt is not None:
        a_x = _amplitude_at(tx, xt, f)
        drift = float(np.polyfit(tx, xt, 1)[0])
    return WaveMotion(a_z, 1.0 / f, a_p, a_x, drift, zt is not None)
