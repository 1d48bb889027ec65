"""Welch spectra with confidence intervals, and which peaks stand above the noise floor.

The paper's Fig. 9 is one Hann window over the whole record: every bin is a single
χ²₂ draw, so its peaks scatter by a factor of ~10 between records. Here the record
(after the first ``skip_s``, the descent) is cut into Hann segments of ``segment_s``
overlapping by half and their periodograms are averaged (:func:`scipy.signal.welch`,
linear detrend per segment). Each bin is then ≈ χ²_ν/ν times the true spectrum with the
equivalent degrees of freedom ν of Welch's formula (Percival & Walden eq. 292b):
ν = 2K / (1 + 2 Σ_{m=1}^{K−1} (1 − m/K) ρ²(m)), ρ(m) the window's overlap correlation.
The (1 − α) interval of the spectrum is [ν P/χ²_{ν,1−α/2}, ν P/χ²_{ν,α/2}].
Averaging several trials' periodograms adds their degrees of freedom (:func:`average`).

**Significance.** The noise floor is a running median of the PSD over ``FLOOR_BINS``
bins divided by the median of χ²_ν/ν (so a flat spectrum has floor = mean level). A bin
is significant when P / floor exceeds χ²_{ν, 1−α/M}/ν with α = ``ALPHA`` over all M bins
tested (Bonferroni: at most a 1 % chance of one false peak in the whole band), bins
below ``MIN_BINS``·Δf left out. Reported peaks are local maxima among significant bins,
strongest first.

Amplitudes are shown on the paper's scale: A = √(2·PSD·ENBW), ENBW = fs Σw²/(Σw)², so a
sine of amplitude A on a bin reads A, as in :mod:`analysis.spectrum`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.ndimage import median_filter
from scipy.signal import get_window
from scipy.stats import chi2

from analysis.errors import SignalError
from analysis.fastsig import welch_psd

SEGMENT_S = 16.0  # Δf = 1/16 Hz: 0.3 Hz and 0.4 Hz are 1.6 bins apart
SKIP_S = 10.0  # the descent from the start is a transient, not a stationary spectrum
CONFIDENCE = 0.95  # the interval drawn around each bin
ALPHA = 0.01  # total false-alarm probability of the significance test over the band
FLOOR_BINS = 41  # running-median width of the noise floor
MIN_BINS = 3.0  # bins below 3Δf are not tested (the detrended DC region, as in spectrum)
WINDOW = "hann"


@dataclass(frozen=True)
class WelchPeak:
    """A significant spectral mode: frequency [Hz], amplitude, its ratio to the floor."""

    freq_hz: float
    amplitude: float
    over_floor: float  # PSD / floor at the peak
    threshold: float  # the ratio significance needed


@dataclass(frozen=True, eq=False)
class WelchSpectrum:
    """Averaged spectrum of one signal (``what``, in ``unit``) with its intervals."""

    what: str
    unit: str
    freq_hz: np.ndarray
    psd: np.ndarray  # unit²/Hz
    amplitude: np.ndarray  # √(2·PSD·ENBW), unit
    lower: np.ndarray  # CONFIDENCE interval of the amplitude
    upper: np.ndarray
    floor: np.ndarray  # noise floor as an amplitude
    threshold: np.ndarray  # significance threshold as an amplitude
    dof: float  # ν per bin
    df_hz: float
    fs_hz: float
    enbw_hz: float
    segment_s: float
    segments: int
    records: int
    peaks: tuple[WelchPeak, ...]
    confidence: float = CONFIDENCE
    alpha: float = ALPHA

    @property
    def peak_freqs_hz(self) -> list[float]:
        return [p.freq_hz for p in self.peaks]

    def dominant_hz(self, fmin_hz: float = 0.0, fmax_hz: float = np.inf) -> float:
        """Frequency of the largest amplitude in [fmin, fmax] (NaN if the band is empty)."""
        keep = (self.freq_hz >= max(fmin_hz, MIN_BINS * self.df_hz)) & (self.freq_hz <= fmax_hz)
        if not keep.any() or not np.any(self.psd[keep] > 0):
            return float("nan")
        return float(self.freq_hz[keep][np.argmax(self.psd[keep])])


@lru_cache(maxsize=64)
def overlap_dof(n_seg: int, k: int, step: int, window: str = WINDOW) -> float:
    """Welch's equivalent degrees of freedom for ``k`` segments of ``n_seg`` samples."""
    w = get_window(window, n_seg, fftbins=True)
    s = float(np.sum(w**2))
    corr = 0.0
    for m in range(1, k):
        lag = m * step
        if lag >= n_seg:
            break
        rho = float(np.sum(w[:n_seg - lag] * w[lag:])) / s
        corr += (1.0 - m / k) * rho**2
    return 2.0 * k / (1.0 + 2.0 * corr)


def welch_spectrum(x: np.ndarray, fs_hz: float, what: str = "signal", unit: str = "",
                   segment_s: float = SEGMENT_S, skip_s: float = SKIP_S) -> WelchSpectrum:
    """Welch spectrum of one record with intervals and significant peaks (module doc)."""
    v = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(v)):
        raise SignalError(what, "non-finite samples")
    if fs_hz <= 0:
        raise SignalError(what, f"sample rate {fs_hz!r} Hz")
    start = int(round(skip_s * fs_hz)) if v.size / fs_hz > 2 * skip_s else 0
    v = v[start:]
    n_seg = min(int(round(segment_s * fs_hz)), v.size)
    if n_seg < 8:
        raise SignalError(what, f"need at least 8 samples for a Welch spectrum, got {v.size}")
    step = n_seg // 2
    k = 1 + (v.size - n_seg) // step
    f, p = welch_psd(v, fs_hz, n_seg, step)  # = scipy.signal.welch, batched
    w = get_window(WINDOW, n_seg, fftbins=True)
    enbw = fs_hz * float(np.sum(w**2)) / float(np.sum(w)) ** 2
    return finish(f, p, overlap_dof(n_seg, k, step), float(fs_hz), enbw, n_seg / fs_hz, k, 1,
                  what, unit)


def average(spectra: Sequence[WelchSpectrum]) -> WelchSpectrum:
    """Average the PSDs of records of equal rate and segment length (the trials of a
    group): the degrees of freedom add up. Others are left out."""
    if not spectra:
        raise SignalError("welch", "no records to average")
    ref = spectra[0]
    same = [s for s in spectra if abs(s.fs_hz - ref.fs_hz) < 1e-9
            and abs(s.segment_s - ref.segment_s) < 1e-9]
    n = min(s.psd.size for s in same)
    psd = np.mean([s.psd[:n] for s in same], axis=0)
    return finish(ref.freq_hz[:n], psd, float(sum(s.dof for s in same)), ref.fs_hz,
                  ref.enbw_hz, ref.segment_s, sum(s.segments for s in same),
                  sum(s.records for s in same), ref.what, ref.unit)


@lru_cache(maxsize=256)
def _chi2(dof: float) -> tuple[float, float, float, object]:
    """χ²_ν quantiles the intervals and the test need (scipy.stats is slow per call)."""
    a = (1.0 - CONFIDENCE) / 2.0
    lo, hi = float(chi2.ppf(a, dof)), float(chi2.ppf(1.0 - a, dof))

    @lru_cache(maxsize=16)
    def needed(m: int) -> float:
        return float(chi2.ppf(1.0 - ALPHA / m, dof) / dof)

    return lo, hi, float(chi2.median(dof) / dof), needed


def finish(freq: np.ndarray, psd: np.ndarray, dof: float, fs_hz: float, enbw_hz: float,
           segment_s: float, segments: int, records: int, what: str, unit: str
           ) -> WelchSpectrum:
    """Intervals, floor, threshold and peaks of an averaged PSD."""
    df = float(freq[1] - freq[0]) if freq.size > 1 else fs_hz
    amp = lambda p: np.sqrt(2.0 * np.maximum(p, 0.0) * enbw_hz)  # noqa: E731
    q_lo, q_hi, med, ratio_needed_of = _chi2(dof)
    lo = dof * psd / q_hi
    hi = dof * psd / q_lo
    tested = (freq >= MIN_BINS * df - 1e-12) & (freq < fs_hz / 2 - 1e-9)  # Nyquist: χ²₁
    floor = np.empty_like(psd)  # from the tested bins only: the detrend empties the lowest
    inner = psd[tested]
    floor[tested] = median_filter(inner, size=min(FLOOR_BINS, inner.size | 1),
                                  mode="nearest") / med if inner.size else inner
    floor[~tested] = floor[tested][0] if inner.size else 0.0
    ratio_needed = ratio_needed_of(max(int(tested.sum()), 1))
    peaks = _peaks(freq, psd, floor, tested, ratio_needed, enbw_hz)
    return WelchSpectrum(what, unit, freq, psd, amp(psd), amp(lo), amp(hi), amp(floor),
                         amp(floor * ratio_needed), dof, df, fs_hz, enbw_hz, segment_s,
                         segments, records, peaks)


def _peaks(freq: np.ndarray, psd: np.ndarray, floor: np.ndarray, tested: np.ndarray,
           ratio_needed: float, enbw_hz: float, max_peaks: int = 5
           ) -> tuple[WelchPeak, ...]:
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(floor > 0, psd / floor, 0.0)
    sig = tested & (ratio > ratio_needed)
    out = []
    for k in np.flatnonzero(sig):
        left = psd[k - 1] if k > 0 else -np.inf
        right = psd[k + 1] if k + 1 < psd.size else -np.inf
        if psd[k] >= left and psd[k] >= right:
            out.append(WelchPeak(float(freq[k]), float(np.sqrt(2.0 * psd[k] * enbw_hz)),
                                 float(ratio[k]), ratio_needed))
    out.sort(key=lambda p: -p.amplitude)
    return tuple(out[:max_peaks])
