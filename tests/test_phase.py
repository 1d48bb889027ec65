"""Phase portraits (Figs. 7–8): an exponentially decaying z̃ draws a known spiral."""

import numpy as np
import pytest

from analysis.phase import compensated_share, eq8_bounds, from_tracking, portrait
from analysis.trajectory import tracking_error
from firmware_protocol.params import Profile, complete

FS = 40.0
A, LAM, W = 0.25, 0.3, 2 * np.pi * 0.1  # z̃ = A e^{-at} cos ωt


def spiral(t):
    e = A * np.exp(-LAM * t) * np.cos(W * t)
    ed = A * np.exp(-LAM * t) * (-LAM * np.cos(W * t) - W * np.sin(W * t))
    return e, ed


def test_decaying_error_traces_the_analytic_spiral():
    p = complete({"PROF_KIND": Profile.HOLD, "PROF_DEPTH": 0.25})
    t = np.arange(int(64 * FS)) / FS
    e, ed = spiral(t)
    te = tracking_error(t, 0.25 + e, p)
    pp = from_tracking(te)
    inner = slice(40, -40)
    np.testing.assert_allclose(pp.e_m, e, atol=1e-12)
    np.testing.assert_allclose(pp.edot_m_s[inner], ed[inner], atol=2e-3 * A * W)
    # the spiral: the angle turns clockwise at ω (z̃ > 0 moves to ż̃ < 0), the scaled
    # radius sqrt(z̃² + (ż̃ + a z̃)²/ω²) decays as A e^{-at}
    r = np.hypot(pp.e_m, (pp.edot_m_s + LAM * pp.e_m) / W)
    np.testing.assert_allclose(r[inner], A * np.exp(-LAM * t[inner]), rtol=5e-3, atol=1e-6)
    assert abs(pp.fixed_point_m) < 1e-3 and pp.tail_radius_m < 1e-3


def test_offset_error_has_a_fixed_point_away_from_origin():
    t = np.arange(int(64 * FS)) / FS
    pp = portrait(t, 0.05 + 0 * t, 0 * t)
    assert pp.fixed_point_m == pytest.approx(0.05) and pp.fixed_point_m_s == 0.0


def test_eq19_bound_read_off_a_constant_offset():
    # FL with a constant disturbance: σ = λ² z̃ settles, z̃ = m⁻¹d/λ³
    lam, d_per_m = 0.8, 0.05
    p = complete({"PROF_KIND": Profile.HOLD, "PROF_DEPTH": 0.25, "CTRL_LAMBDA": lam})
    t = np.arange(int(64 * FS)) / FS
    z = 0.25 + d_per_m / lam**3 + 0 * t
    b = eq8_bounds(tracking_error(t, z, p), t_from_s=10.0)
    assert b.bound_m_s3 == pytest.approx(d_per_m, rel=1e-9)
    assert b.residual_rms_m_s3 == pytest.approx(d_per_m, rel=1e-6)  # σ̇ + λσ = m⁻¹d (eq. 8)
    assert compensated_share(0.01, 0.05) == pytest.approx(0.8)
