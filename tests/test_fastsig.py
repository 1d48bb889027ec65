"""The report's fast signal kernels give scipy's numbers."""

import numpy as np
import pytest
from scipy.signal import savgol_filter, welch

from analysis.fastsig import savgol, welch_psd


@pytest.mark.parametrize("n,order,deriv", [(61, 5, 0), (61, 5, 1), (61, 5, 2), (7, 5, 2),
                                           (161, 5, 1)])
def test_savgol_equals_scipys_interp_mode(n, order, deriv):
    x = np.cumsum(np.random.default_rng(n + deriv).normal(size=900))
    ref = savgol_filter(x, n, order, deriv=deriv, delta=0.025, mode="interp")
    np.testing.assert_allclose(savgol(x, n, order, deriv, 0.025), ref,
                               rtol=1e-9, atol=1e-9 * np.max(np.abs(ref)))


@pytest.mark.parametrize("n_seg,step", [(640, 320), (32, 16), (255, 127)])
def test_welch_equals_scipys(n_seg, step):
    x = np.random.default_rng(n_seg).normal(size=2560) + np.linspace(0, 3, 2560)
    f, p = welch(x, fs=40.0, window="hann", nperseg=n_seg, noverlap=n_seg - step,
                 detrend="linear", scaling="density")
    f2, p2 = welch_psd(x, 40.0, n_seg, step)
    np.testing.assert_allclose(f2, f)
    np.testing.assert_allclose(p2, p, rtol=1e-10, atol=1e-14)
