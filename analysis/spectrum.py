"""One-sided amplitude spectrum (paper Fig. 9) and its peaks.

Convention (docs/analysis.md): the mean is removed, the record is trimmed to a whole
number of profile periods where the profile has a period (and the record holds at
least one), a periodic Hann window w is applied and the amplitude is
``A_k = 2·|X_k| / Σw`` (DC and Nyquist not doubled), so a sine of amplitude A on a bin
reads A. Peaks come from :func:`scipy.signal.find_peaks` on that amplitude, ignoring
bins below 3Δf; each peak's frequency and amplitude are refined with the Hann
two-bin interpolation (δ = (2r − 1)/(1 + r), r the larger neighbour over the peak;
A = A_k·(1 − δ²)·πδ/sin πδ), which removes the window's scalloping loss off bins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks, get_window

from analysis.errors import SignalError

WINDOW = "hann"
MIN_BIN_FACTOR = 3.0  # peaks below MIN_BIN_FACTOR·Δf are ignored
PEAK_REL_PROMINENCE = 0.05  # a peak must stand out by 5 % of the largest amplitude


@dataclass(frozen=True)
class Peak:
    """One spectral mode: refined frequency [Hz] and amplitude (signal units)."""

    freq_hz: float
    amplitude: float
    bin_freq_hz: float
    bin_amplitude: float


@dataclass(frozen=True, eq=False)
class Spectrum:
    """A one-sided amplitude spectrum with the facts needed to read it."""

    freq_hz: np.ndarray
    amplitude: np.ndarray
    df_hz: float
    fs_hz: float
    n: int
    duration_s: float
    trimmed_s: float
    window: str
    peaks: tuple[Peak, ...]

    @property
    def peak_freqs_hz(self) -> list[float]:
        """Peak frequencies, strongest first."""
        return [p.freq_hz for p in self.peaks]


def trim_to_periods(n: int, fs_hz: float, period_s: float | None) -> int:
    """Samples to keep so the record is a whole number of periods (≥ 1), else ``n``."""
    if not period_s or period_s <= 0:
        return n
    per = period_s * fs_hz
    whole = int(np.floor(n / per + 1e-9))
    if whole < 1:
        return n
    return int(round(whole * per))


def _refine(amp: np.ndarray, k: int, df: float) -> tuple[float, float]:
    """Hann two-bin interpolation around bin ``k``: (frequency, amplitude)."""
    if k <= 0 or k >= amp.size - 1 or amp[k] <= 0:
        return k * df, float(amp[k])
    left, right = amp[k - 1], amp[k + 1]
    sign = 1.0 if right >= left else -1.0
    r = max(left, right) / amp[k]
    delta = min(max((2.0 * r - 1.0) / (1.0 + r), 0.0), 0.5)
    corr = 1.0 if delta < 1e-9 else (1.0 - delta**2) * np.pi * delta / np.sin(np.pi * delta)
    return (k + sign * delta) * df, float(amp[k] * corr)


def find_modes(freq_hz: np.ndarray, amplitude: np.ndarray, df_hz: float,
               max_peaks: int = 5) -> tuple[Peak, ...]:
    """Peaks of an amplitude spectrum, strongest first, bins below 3Δf ignored."""
    amp = np.asarray(amplitude, dtype=float)
    if amp.size < 3 or not np.any(amp > 0):
        return ()
    lo = int(np.ceil(MIN_BIN_FACTOR - 1e-9))
    top = float(amp[lo:].max()) if amp.size > lo else 0.0
    if top <= 0:
        return ()
    # peaks of the whole spectrum, then drop those below 3Δf: masking first would turn
    # the leakage skirt of a low line into a false peak at the 3Δf edge
    idx, _ = find_peaks(amp, prominence=PEAK_REL_PROMINENCE * top)
    idx = idx[idx >= lo]
    order = idx[np.argsort(amp[idx])[::-1]][:max_peaks]
    out = []
    for k in order:
        f, a = _refine(amp, int(k), df_hz)
        out.append(Peak(float(f), a, float(freq_hz[k]), float(amp[k])))
    out.sort(key=lambda p: -p.amplitude)
    return tuple(out)


def amplitude_spectrum(x: np.ndarray, fs_hz: float, period_s: float | None = None,
                       max_peaks: int = 5) -> Spectrum:
    """One-sided amplitude spectrum of a uniformly sampled ``x`` (see module doc)."""
    v = np.asarray(x, dtype=float)
    if v.ndim != 1 or v.size < 8:
        raise SignalError("spectrum", f"need at least 8 samples, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise SignalError("spectrum", "non-finite samples")
    if fs_hz <= 0:
        raise SignalError("spectrum", f"sample rate {fs_hz!r} Hz")
    n_all = v.size
    n = trim_to_periods(n_all, fs_hz, period_s)
    seg = v[:n] - np.mean(v[:n])
    w = get_window(WINDOW, n, fftbins=True)
    spec = np.fft.rfft(seg * w)
    amp = np.abs(spec) / np.sum(w)
    amp[1:] *= 2.0
    if n % 2 == 0:
        amp[-1] /= 2.0
    df = fs_hz / n
    freq = np.arange(amp.size) * df
    return Spectrum(freq, amp, df, float(fs_hz), n, n / fs_hz, (n_all - n) / fs_hz, WINDOW,
                    find_modes(freq, amp, df, max_peaks))
