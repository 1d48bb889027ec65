"""Tracking metrics on step responses with known answers."""

import math

import numpy as np
import pytest

from analysis.metrics import group_stats, mean_std, overshoot, settling_time, tracking

FS = 40.0
T = np.arange(int(64 * FS)) / FS


def test_first_order_step_settles_at_tau_ln10():
    tau = 3.0
    z = 0.25 * (1 - np.exp(-T / tau))
    m = tracking(T, z, np.full_like(T, 0.25))
    # band: 10 % of the 0.25 m step -> |z̃| <= 0.025 from t = tau ln 10
    assert m.settling_time_s == pytest.approx(tau * math.log(10), abs=1 / FS + 1e-9)
    assert m.overshoot_m == 0.0 and abs(m.steady_state_error_m) < 1e-6
    assert m.iae_m_s == pytest.approx(0.25 * tau, rel=1e-3)
    assert m.rms_error_m == pytest.approx(
        0.25 * math.sqrt(tau / 2 * (1 - math.exp(-2 * 64 / tau)) / 64), rel=1e-2)


def test_underdamped_step_overshoot_and_offset():
    zeta, wn = 0.3, 1.0
    wd = wn * math.sqrt(1 - zeta**2)
    step = 1 - np.exp(-zeta * wn * T) * (np.cos(wd * T) + zeta / math.sqrt(1 - zeta**2)
                                         * np.sin(wd * T))
    z = 0.2 * step + 0.03  # settles 3 cm deeper than z_d = 0.2... offset from z(0)
    zd = np.full_like(T, 0.23 - 0.03)
    os_m, frac = overshoot(0.2 * step, np.full_like(T, 0.2))
    assert frac == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-3)
    m = tracking(T, z, zd)
    assert m.steady_state_error_m == pytest.approx(0.03, abs=1e-4)
    assert m.steady_state_rms_m == pytest.approx(0.03, abs=1e-4)
    # classic settling time within 10 % (envelope e^{-ζωt}/sqrt(1-ζ²) <= 0.1)
    env_bound = math.log(10 / math.sqrt(1 - zeta**2)) / (zeta * wn)
    assert m.settling_time_s <= env_bound + 0.05


def test_never_settling_is_nan():
    assert math.isnan(settling_time(T, 0.2 * np.sin(T) * (T > 30)))


def test_mean_std_per_group():
    rows = [{"c": "FL", "x": 1.0}, {"c": "FL", "x": 3.0}, {"c": "AFFL", "x": 2.0},
            {"c": "AFFL", "x": float("nan")}]
    g = group_stats(rows, ["x"], ["c"])
    assert g["FL"]["x"].mean == 2.0 and g["FL"]["x"].std == pytest.approx(math.sqrt(2))
    assert g["AFFL"]["x"].n == 1 and g["AFFL"]["x"].std == 0.0
    assert mean_std([]).n == 0
