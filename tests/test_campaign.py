"""Campaign summaries: median and 5-95 % per group, and group Welch spectra."""

import numpy as np
import pytest

from analysis.campaign import distribution, group_distributions
from analysis.pipeline import analyse
from analysis.synthetic import dive


def test_distribution_is_numpys_percentiles_over_finite_values():
    v = list(np.arange(101.0)) + [float("nan"), None]
    d = distribution(v)
    assert (d.median, d.p5, d.p95, d.n) == (50.0, 5.0, 95.0, 101)
    short = distribution([1.0, 3.0])
    assert short.median == 2.0 and np.isnan(short.p5) and short.n == 2


def test_group_distributions_and_the_reports_group_spectra():
    rows = [{"g": "a", "x": float(i)} for i in range(10)] + [{"g": "b", "x": 5.0}]
    out = group_distributions(rows, ["x"], ["g"])
    assert out["a"]["x"].median == pytest.approx(4.5) and out["b"]["x"].n == 1
    rep = analyse([dive("AFFL", seed=s, name=f"a{s}") for s in range(3)]
                  + [dive("FL", seed=s, name=f"f{s}") for s in range(2)])
    assert rep.distributions["hold/AFFL"]["rms_error_m"].n == 3
    w = rep.welch_groups["hold/AFFL"]["depth_error"]
    one = rep.results[0].welch["depth_error"]
    assert w.records == 3 and w.dof == pytest.approx(3 * one.dof)
    assert w.peaks and w.peaks[0].freq_hz == pytest.approx(0.4, abs=w.df_hz)  # the ripple
