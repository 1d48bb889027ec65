"""Welch spectra with error bars: white noise of known level, a sine in noise, averaging."""

import numpy as np
import pytest

from analysis.welch import average, overlap_dof, welch_spectrum

FS = 40.0
N = 2560


def test_white_noise_level_dof_and_interval_coverage():
    rng = np.random.default_rng(1)
    sigma = 0.3
    true_psd = sigma**2 / (FS / 2)  # one-sided density of white noise
    ratios, covered = [], []
    for _ in range(40):
        w = welch_spectrum(rng.normal(0, sigma, N), FS, skip_s=0.0)
        band = (w.freq_hz > 0.5) & (w.freq_hz < 19.0)
        ratios.append(w.psd[band] / true_psd)
        amp_true = np.sqrt(2 * true_psd * w.enbw_hz)
        covered.append((w.lower[band] <= amp_true) & (amp_true <= w.upper[band]))
    r = np.concatenate(ratios)
    assert r.mean() == pytest.approx(1.0, rel=0.03)
    assert r.var() == pytest.approx(2.0 / w.dof, rel=0.15)  # P/true ~ chi2_nu/nu
    assert np.mean(np.concatenate(covered)) == pytest.approx(0.95, abs=0.02)


def test_dof_of_half_overlapped_hann_segments():
    assert overlap_dof(640, 1, 320) == pytest.approx(2.0)
    rho = 1 / 6  # Hann overlapped by half
    assert overlap_dof(640, 7, 320) == pytest.approx(14 / (1 + 2 * (6 / 7) * rho**2), rel=1e-3)


def test_a_sine_in_noise_is_significant_at_its_frequency_and_reads_its_amplitude():
    rng = np.random.default_rng(2)
    t = np.arange(N) / FS
    w = welch_spectrum(0.05 * np.sin(2 * np.pi * 0.375 * t) + rng.normal(0, 0.05, N), FS,
                       skip_s=0.0)
    assert w.peaks and w.peaks[0].freq_hz == pytest.approx(0.375, abs=w.df_hz)
    assert w.peaks[0].amplitude == pytest.approx(0.05, rel=0.2)
    assert w.peaks[0].over_floor > w.peaks[0].threshold


def test_white_noise_has_few_false_peaks_at_the_stated_level():
    rng = np.random.default_rng(3)
    false = sum(bool(welch_spectrum(rng.normal(size=N), FS, skip_s=0.0).peaks)
                for _ in range(60))
    assert false <= 3  # 1 % nominal; ≈ 2 % measured over 200 draws (the floor is estimated)


def test_averaging_trials_adds_degrees_of_freedom():
    rng = np.random.default_rng(4)
    parts = [welch_spectrum(rng.normal(size=N), FS) for _ in range(4)]
    avg = average(parts)
    assert avg.dof == pytest.approx(4 * parts[0].dof) and avg.records == 4
    assert np.all(avg.upper / avg.lower < parts[0].upper / parts[0].lower)
