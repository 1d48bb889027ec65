"""Two signal kernels the report runs on every trial, made cheap for campaigns.

:func:`savgol` is :func:`scipy.signal.savgol_filter` with ``mode="interp"`` (same
numbers to rounding; tests compare them), with its centre coefficients and edge
fits precomputed once per (window, order, derivative, spacing) instead of refitting the
edges on every call. :func:`welch_psd` is :func:`scipy.signal.welch` (Hann, linear
detrend per segment, one-sided density) on a strided view with one batched FFT.
Both matter only for speed: a report over 1000 dives calls them tens of thousands of
times (bench/bench_analysis.py).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.signal import get_window, savgol_coeffs


@lru_cache(maxsize=64)
def _sg(n: int, polyorder: int, deriv: int, delta: float
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(convolution kernel, left-edge matrix, right-edge matrix) of one SG filter: the
    edges evaluate the polynomial fitted to the first / last n samples (scipy's interp)."""
    kernel = savgol_coeffs(n, polyorder, deriv=deriv, delta=delta, use="conv")
    half = n // 2
    x = (np.arange(n, dtype=float) - half) / half  # scaled positions: a well-posed fit
    pinv = np.linalg.pinv(np.vander(x, polyorder + 1, increasing=True))

    def at(pos: np.ndarray) -> np.ndarray:  # d^deriv/dt^deriv of the fit at positions
        d = np.zeros((pos.size, polyorder + 1))
        for p in range(deriv, polyorder + 1):
            coef = float(np.prod(np.arange(p - deriv + 1, p + 1))) if deriv else 1.0
            d[:, p] = coef * pos ** (p - deriv)
        return d @ pinv / (half * delta) ** deriv

    return kernel, at(x[:half]), at(x[n - half:])


def savgol(x: np.ndarray, n: int, polyorder: int, deriv: int = 0, delta: float = 1.0
           ) -> np.ndarray:
    """Savitzky–Golay filter, ``mode="interp"`` (see module doc); ``x.size >= n``."""
    v = np.asarray(x, dtype=float)
    kernel, left, right = _sg(int(n), int(polyorder), int(deriv), float(delta))
    out = np.empty_like(v)
    half = n // 2
    out[half: v.size - half] = np.convolve(v, kernel, mode="valid")
    out[:half] = left @ v[:n]
    out[v.size - half:] = right @ v[v.size - n:]
    return out


@lru_cache(maxsize=16)
def _welch_setup(n_seg: int) -> tuple[np.ndarray, np.ndarray, float]:
    w = get_window("hann", n_seg, fftbins=True)
    t = np.arange(n_seg, dtype=float)
    q, _ = np.linalg.qr(np.column_stack([np.ones(n_seg), t - t.mean()]))
    return w, q, float(np.sum(w**2))


def welch_psd(x: np.ndarray, fs_hz: float, n_seg: int, step: int
              ) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies, one-sided PSD) as ``scipy.signal.welch(x, fs, 'hann', n_seg,
    n_seg - step, detrend='linear', scaling='density')``."""
    v = np.asarray(x, dtype=float)
    w, q, s2 = _welch_setup(int(n_seg))
    segs = sliding_window_view(v, n_seg)[::step]
    segs = segs - (segs @ q) @ q.T  # linear detrend of each segment
    spec = np.fft.rfft(segs * w, axis=1)
    p = np.mean(spec.real**2 + spec.imag**2, axis=0) / (fs_hz * s2)
    if n_seg % 2 == 0:
        p[1:-1] *= 2.0
    else:
        p[1:] *= 2.0
    return np.fft.rfftfreq(n_seg, 1.0 / fs_hz), p
