"""Desired trajectory, the Savitzky–Golay differentiator and σ of eq. (7)."""

import numpy as np
import pytest

from analysis.errors import SignalError
from analysis.trajectory import (
    check_against,
    derivatives,
    desired,
    sigma,
    tracking_error,
    uniform,
)
from firmware_protocol.params import Profile, complete

FS = 40.0


def test_sine_profile_and_analytic_derivatives():
    p = complete({"PROF_KIND": Profile.SINE, "PROF_DEPTH": 0.3, "PROF_AMPL": 0.2,
                  "PROF_PERIOD": 30.0})
    t = np.array([0.0, 7.5, 15.0])
    d = desired(t, p)
    w = 2 * np.pi / 30
    np.testing.assert_allclose(d.z_d_m, [0.3, 0.5, 0.3], atol=1e-12)
    np.testing.assert_allclose(d.zdot_d_m_s, [0.2 * w, 0.0, -0.2 * w], atol=1e-12)
    np.testing.assert_allclose(d.zddot_d_m_s2, [0.0, -0.2 * w**2, 0.0], atol=1e-12)


def test_hold_and_steps_profiles():
    t = np.array([0.0, 10.0, 20.0])
    hold = desired(t, complete({"PROF_KIND": Profile.HOLD, "PROF_DEPTH": 0.25}))
    np.testing.assert_allclose(hold.z_d_m, 0.25)
    steps = desired(t, complete({"PROF_KIND": Profile.STEPS, "PROF_DEPTH": 0.2,
                                 "PROF_AMPL": 0.1, "PROF_PERIOD": 30.0}))
    np.testing.assert_allclose(steps.z_d_m, [0.2, 0.2, 0.3])


def test_savitzky_golay_derivatives_of_a_sine():
    t = np.arange(int(64 * FS)) / FS
    w = 2 * np.pi * 0.1
    x, xd, xdd = derivatives(t, np.sin(w * t))
    inner = slice(40, -40)
    np.testing.assert_allclose(xd[inner], w * np.cos(w * t[inner]), atol=1e-3 * w)
    np.testing.assert_allclose(xdd[inner], -w**2 * np.sin(w * t[inner]), atol=2e-3 * w**2)


def test_sigma_is_eq7_and_zero_for_perfect_tracking():
    lam = 0.8
    assert sigma(np.array([1.0]), np.array([2.0]), np.array([3.0]), lam)[0] == pytest.approx(
        3 + 2 * lam * 2 + lam**2)
    p = complete({"PROF_KIND": Profile.SINE, "PROF_PERIOD": 30.0, "CTRL_LAMBDA": lam})
    t = np.arange(int(64 * FS)) / FS
    te = tracking_error(t, desired(t, p).z_d_m, p)
    assert np.max(np.abs(te.sigma_m_s2[40:-40])) < 1e-4
    assert te.lambda_1_s == lam and te.dt_s == pytest.approx(0.025)


def test_uneven_time_is_resampled_and_bad_input_named():
    t = np.r_[np.arange(10) * 0.025, 0.3 + np.arange(10) * 0.025]
    tu, xu = uniform(t, t * 2)
    assert np.allclose(np.diff(tu), 0.025) and np.allclose(xu, tu * 2)
    with pytest.raises(SignalError, match="depth"):
        uniform(np.array([0.0, 1.0, 1.0, 2.0]), np.zeros(4), "depth")


def test_check_against_on_board_estimate():
    t = np.arange(2560) / FS
    ours = np.sin(t)
    c = check_against("zdot", t, ours, t[::20], np.sin(t[::20]) + 0.01)
    assert c is not None and c.n == 128
    assert c.rms_diff == pytest.approx(0.01, rel=1e-6) and c.correlation > 0.999


@pytest.mark.parametrize("kind", [Profile.HOLD, Profile.SINE, Profile.STEPS, Profile.ISOBAR])
def test_firmware_profile_matches_the_written_formulas(kind):
    from analysis.trajectory import analytic_desired
    p = complete({"PROF_KIND": kind, "PROF_DEPTH": 0.3, "PROF_AMPL": 0.1, "PROF_PERIOD": 20.0})
    t = np.arange(0, 64, 0.025)
    a, b = desired(t, p), analytic_desired(t, p)
    for x, y in [(a.z_d_m, b.z_d_m), (a.zdot_d_m_s, b.zdot_d_m_s),
                 (a.zddot_d_m_s2, b.zddot_d_m_s2), (a.zdddot_d_m_s3, b.zdddot_d_m_s3)]:
        np.testing.assert_allclose(x, y, atol=1e-12)
