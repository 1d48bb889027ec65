"""One-sided amplitude spectrum of d̂ (Fig. 9): analytic sines on and off bins."""

import numpy as np
import pytest

from analysis.errors import SignalError
from analysis.spectrum import amplitude_spectrum, trim_to_periods

FS = 40.0
T = np.arange(int(64 * FS)) / FS
DF = 1.0 / 64.0


@pytest.mark.parametrize("f0,offset_bins", [(0.4, 0.0), (0.4, 0.5), (0.4, 0.25), (1.3, 0.37),
                                            (5 / 64, 0.5)])
def test_sine_amplitude_within_1pct_and_frequency_within_one_bin(f0, offset_bins):
    f = f0 + offset_bins * DF
    x = 0.02 + 0.7 * np.sin(2 * np.pi * f * T + 0.3) + 0.25 * np.sin(2 * np.pi * 3.1 * T)
    s = amplitude_spectrum(x, FS)
    assert s.df_hz == pytest.approx(DF) and s.window == "hann"
    top, second = s.peaks[0], s.peaks[1]
    assert abs(top.freq_hz - f) <= DF and top.amplitude == pytest.approx(0.7, rel=0.01)
    assert abs(second.freq_hz - 3.1) <= DF and second.amplitude == pytest.approx(0.25, rel=0.01)


def test_on_bin_sine_reads_its_amplitude_in_the_raw_spectrum():
    x = 1.5 * np.sin(2 * np.pi * 0.5 * T)
    s = amplitude_spectrum(x, FS)
    k = int(round(0.5 / s.df_hz))
    assert s.amplitude[k] == pytest.approx(1.5, rel=1e-9)
    assert s.amplitude[0] == pytest.approx(0.0, abs=1e-12)  # mean removed


def test_bins_below_three_df_are_ignored():
    x = 2.0 * np.sin(2 * np.pi * 2 * DF * T) + 0.1 * np.sin(2 * np.pi * 0.4 * T)
    s = amplitude_spectrum(x, FS)
    assert all(p.freq_hz >= 3 * s.df_hz - 1e-12 for p in s.peaks)
    assert s.peaks[0].freq_hz == pytest.approx(0.4, abs=DF)


def test_record_is_trimmed_to_whole_profile_periods():
    assert trim_to_periods(2560, FS, 30.0) == 2400  # 64 s -> 60 s = 2 periods
    assert trim_to_periods(2560, FS, 100.0) == 2560  # shorter than one period: kept
    x = 0.3 * np.sin(2 * np.pi * T / 30.0) + 0.05 * np.sin(2 * np.pi * 0.4 * T)
    s = amplitude_spectrum(x, FS, period_s=30.0)
    assert s.n == 2400 and s.trimmed_s == pytest.approx(4.0) and s.df_hz == pytest.approx(1 / 60)
    k = int(round((1 / 30) / s.df_hz))
    assert s.amplitude[k] == pytest.approx(0.3, rel=1e-6)  # the profile line lies on a bin


def test_strongest_first_and_short_input_named():
    x = 0.1 * np.sin(2 * np.pi * 0.4 * T) + 0.3 * np.sin(2 * np.pi * 1.0 * T)
    s = amplitude_spectrum(x, FS)
    assert s.peak_freqs_hz[0] == pytest.approx(1.0, abs=DF)
    with pytest.raises(SignalError, match="spectrum"):
        amplitude_spectrum(np.ones(4), FS)
