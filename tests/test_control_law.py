"""The control law against hand computations: sigma (eq. 7), memberships, projection (eq. 13),
the FL term (eq. 4), the sketch's units quirk, and the two observer discretisations."""

import numpy as np
import pytest

from ada_ground.control import gains
from ada_ground.control.adaptive import adapt_projected
from ada_ground.control.fuzzy import DC_2017, memberships_2017, memberships_paper
from ada_ground.control.hardware import ALPHA_MAX_DEG, V_STROKE_M3
from ada_ground.control.law import (
    CS_SIZE,
    D0,
    O_ALPHA,
    O_DHAT,
    O_SIGMA,
    OUT_SIZE,
    law_2017,
    law_paper,
)
from ada_ground.control.observer import smo_stage, smo_stage_2017
from ada_ground.control.profiles import SINE, STEPS, desired


def _run_paper(params, z, zd=(0.25, 0.0, 0.0, 0.0), gamma=0.0, cs=None):
    p = gains.pack(params)
    cs = np.zeros(CS_SIZE) if cs is None else cs
    out = np.zeros(OUT_SIZE)
    law_paper(cs, p, z, *zd, gamma, 0.025, np.zeros(15), out)
    return cs, out


def test_sigma_is_eq7_and_fl_term_is_eq4() -> None:
    lam, m, alpha, rho = 0.8, 0.37577, 40.0, 1000.0
    cs = np.zeros(CS_SIZE)
    # observer states chosen so that after one update x2 = 0.01, y2 = -0.02 exactly:
    # x1 = z keeps sat = 0, so x2 <- x2 (1 - dt / tau)
    z = 0.20
    cs[0], cs[1] = z, 0.01 / (1 - 0.025 / 0.2)
    cs[2], cs[3] = 0.01, -0.02 / (1 - 0.025 / 0.2)
    zd = (0.25, 0.001, 0.0005, 0.0002)
    cs, out = _run_paper({"CTRL_KIND": 0, "CTRL_ALPHA": alpha}, z, zd, gamma=5.0, cs=cs)
    e0, e1, e2 = z - 0.25, 0.01 - 0.001, -0.02 - 0.0005
    assert out[O_SIGMA] == pytest.approx(e2 + 2 * lam * e1 + lam**2 * e0, rel=1e-12)
    v = V_STROKE_M3 * 5.0 / ALPHA_MAX_DEG
    u = v - m * (0.0002 - 3 * lam * e2 - 3 * lam**2 * e1 - lam**3 * e0) / (alpha * rho * 9.81)
    assert out[O_ALPHA] == pytest.approx(np.clip(u / V_STROKE_M3 * ALPHA_MAX_DEG, -57.5, 57.5),
                                         rel=1e-9)
    assert out[O_DHAT] == 0.0


@pytest.mark.parametrize("n", [3, 5, 7, 15])
def test_paper_memberships_partition_unity(n: int) -> None:
    psi = np.zeros(15)
    for s in np.linspace(-3.0, 3.0, 601):
        memberships_paper(s, 0.5, n, psi)
        assert psi[:n].sum() == pytest.approx(1.0, abs=1e-12)
        assert np.all(psi[:n] >= 0)
    memberships_paper(0.0, 0.5, n, psi)
    assert psi[n // 2] == pytest.approx(1.0)
    memberships_paper(5.0, 0.5, n, psi)  # beyond +2 Phi the outer set is a shoulder
    assert psi[n - 1] == 1.0


def test_sketch_memberships_unnormalised_shape() -> None:
    phi = np.float32(0.5)
    psi = np.zeros(15, dtype=np.float32)
    dc = phi * DC_2017
    for s in np.linspace(-0.5, 0.5, 201, dtype=np.float32):  # inside [-Phi, Phi]: sum 1
        memberships_2017(np.float32(s), phi, psi)
        assert psi[:7].sum() == pytest.approx(1.0, abs=1e-6)
    memberships_2017(np.float32(0.0), phi, psi)
    assert list(psi[:7]) == [0, 0, 0, 1, 0, 0, 0]
    memberships_2017(np.float32(0.75), phi, psi)  # half way down Psi6's outer ramp
    assert psi[6] == pytest.approx(0.5, abs=1e-6) and psi[:6].sum() == 0
    memberships_2017(np.float32(-0.75), phi, psi)
    assert psi[0] == pytest.approx(0.5, abs=1e-6) and psi[1:7].sum() == 0
    for s in (1.0001, 3.0, -1.0001, -7.0):  # outside +-2 Phi nothing fires
        memberships_2017(np.float32(s), phi, psi)
        assert psi[:7].sum() == 0
    memberships_2017(dc[4], phi, psi)  # peak of Psi2 at -Phi/40
    assert psi[2] == pytest.approx(1.0)


def test_projection_keeps_norm_within_delta() -> None:
    rng = np.random.default_rng(1)
    d = np.zeros(7)
    psi = np.zeros(15)
    delta = 0.1
    for _ in range(5000):
        s = rng.normal(0, 0.5)
        memberships_paper(s, 0.05, 7, psi)
        adapt_projected(d, psi, 7, 50.0, s, delta, 0.025)
        assert np.linalg.norm(d) <= delta * (1 + 1e-12)
    assert np.linalg.norm(d) > 0.5 * delta  # it did reach the boundary


def test_adaptation_inside_ball_is_eq11() -> None:
    d = np.array([0.01, -0.02, 0.0, 0.0, 0.0])
    psi = np.array([0.0, 0.25, 0.75, 0.0, 0.0] + [0.0] * 10)
    want = d + 0.025 * 2.0 * 0.3 * psi[:5]
    adapt_projected(d, psi, 5, 2.0, 0.3, 10.0, 0.025)
    np.testing.assert_allclose(d, want, rtol=1e-14)


def test_projection_tangential_on_boundary() -> None:
    d = np.array([0.1, 0.0, 0.0])
    psi = np.array([0.5, 0.5, 0.0] + [0.0] * 12)  # outward: D . Psi > 0 with sigma > 0
    adapt_projected(d, psi, 3, 1.0, 0.1, 0.1, 0.025)
    assert np.linalg.norm(d) <= 0.1 * (1 + 1e-12)
    assert d[1] > 0  # the tangential part was applied


def test_sketch_units_quirk_pulls_to_zero() -> None:
    """With zero error, the sketch commands gamma / 57.5 'degrees' (a fraction as degrees)."""
    p = gains.pack({"CTRL_KIND": 0, "CTRL_ALPHA": 0.03}).astype(np.float32)
    cs = np.zeros(CS_SIZE, dtype=np.float32)
    cs[0] = np.float32(0.25)  # observer at rest on z: no velocity, no acceleration
    out = np.zeros(OUT_SIZE)
    f = np.float32
    a = law_2017(cs, p, f(0.25), f(0.25), f(0), f(0), f(0), f(23.0), np.zeros(15, np.float32),
                 out)
    assert a == pytest.approx(23.0 / 57.5, rel=1e-6)
    assert float(np.float32(a)) == a  # a float32 value: the sketch computes in float


def test_sketch_dhat_is_minus_m_times_internal() -> None:
    p = gains.pack({"CTRL_KIND": 1, "CTRL_PHI": 0.3, "CTRL_FUZZ_W": 0.5}).astype(np.float32)
    cs = np.zeros(CS_SIZE, dtype=np.float32)
    cs[0] = np.float32(0.25)
    cs[D0 + 3] = np.float32(0.01)  # the set at sigma = 0 (internal m/s^3)
    out = np.zeros(OUT_SIZE)
    f = np.float32
    law_2017(cs, p, f(0.25), f(0.25), f(0), f(0), f(0), f(0), np.zeros(15, np.float32), out)
    assert out[O_DHAT] == pytest.approx(-0.37577 * 0.01, rel=1e-6)


@pytest.mark.parametrize("stage,gain", [(smo_stage, 1.0), (smo_stage_2017, 0.75)])
def test_observer_ramp_gain(stage, gain) -> None:  # noqa: ANN001
    """On a 0.05 m/s ramp the paper's Euler observer converges to the slope; the sketch's
    update order gives (1 - dt rho) = 0.75 of it."""
    x1 = x2 = 0.0
    for k in range(400):
        x1, x2 = stage(x1, x2, 0.05 * k * 0.025, 10.0, 0.2, 0.025, 1.0)
    assert x2 == pytest.approx(gain * 0.05, rel=1e-6)


def test_profiles_derivatives() -> None:
    t = 7.3
    w = 2 * np.pi / 30
    zd = desired(SINE, t, 0.25, 0.2, 30.0)
    assert zd == pytest.approx((0.25 + 0.2 * np.sin(w * t), 0.2 * w * np.cos(w * t),
                                -0.2 * w**2 * np.sin(w * t), -0.2 * w**3 * np.cos(w * t)))
    h = 1e-4
    up = desired(SINE, t + h, 0.25, 0.2, 30.0)[2]
    down = desired(SINE, t - h, 0.25, 0.2, 30.0)[2]
    num = (up - down) / (2 * h)
    assert zd[3] == pytest.approx(num, rel=1e-6)
    assert desired(STEPS, 5.0, 0.25, 0.1, 20.0)[0] == 0.25
    assert desired(STEPS, 15.0, 0.25, 0.1, 20.0)[0] == pytest.approx(0.35)
