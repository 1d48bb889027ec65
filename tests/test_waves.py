"""Linear wave theory: dispersion, orbit semi-axes and pressure for the paper's case, and a
neutrally buoyant body in the simulated plant riding the particle orbit."""

import math

import numpy as np
import pytest

from ada_ground.sim.plant import PlantConfig, rk4_step
from ada_ground.sim.waves import isobar_amplitude, kinematics, orbit_semi_axes, wave_number

H, T, DEPTH, Z = 0.20, 1.5, 1.0, 0.25


def test_dispersion_paper_case() -> None:
    k = wave_number(T, DEPTH)
    assert k == pytest.approx(1.875, abs=0.002)  # physics-notes
    assert 2 * math.pi / k == pytest.approx(3.35, abs=0.01)
    w = 2 * math.pi / T
    assert w * w == pytest.approx(9.81 * k * math.tanh(k * DEPTH), rel=1e-12)
    assert 2 * math.pi / wave_number(T, 100.0) == pytest.approx(3.51, abs=0.01)  # deep water


def test_orbit_and_pressure_amplitudes() -> None:
    hor, ver = orbit_semi_axes(H, T, DEPTH, Z)
    assert hor == pytest.approx(0.068, abs=0.001)
    assert ver == pytest.approx(0.060, abs=0.001)
    k = wave_number(T, DEPTH)
    p_amp = kinematics(0.1, k, 2 * math.pi / T, DEPTH, 1000.0, 9.81, 0.0, Z, 0.0)[5]
    assert p_amp / 100 == pytest.approx(6.35, abs=0.02)  # mbar at fixed depth
    hd, vd = orbit_semi_axes(H, T, 100.0, Z)
    assert hd == pytest.approx(0.064, abs=0.001) and vd == pytest.approx(0.064, abs=0.001)
    assert isobar_amplitude(H, T, DEPTH, Z) == pytest.approx(p_amp / (1000 * 9.81), rel=1e-12)


def test_velocity_is_time_derivative_of_elevation_at_surface() -> None:
    k = wave_number(T, DEPTH)
    w = 2 * math.pi / T
    h = 1e-5
    # at z = 0 the vertical velocity (down) equals -d eta / dt
    eta = [kinematics(0.1, k, w, DEPTH, 1000.0, 9.81, 0.3, 0.0, t)[0] for t in (1 - h, 1 + h)]
    w_down = kinematics(0.1, k, w, DEPTH, 1000.0, 9.81, 0.3, 0.0, 1.0)[2]
    assert w_down == pytest.approx(-(eta[1] - eta[0]) / (2 * h), rel=1e-6)


def test_neutral_body_rides_the_particle_orbit() -> None:
    """Neutral, incompressible, started with the water's velocity: it moves with the water,
    vertical semi-axis 60 mm, horizontal 68 mm (within 3 %), drifting with Stokes drift."""
    cfg = PlantConfig(trim_cm3=0.0, kappa_hull_1_pa=0.0, kappa_water_1_pa=0.0,
                      wave_height_m=H, wave_period_s=T, water_depth_m=DEPTH)
    p = cfg.to_vector(0.0)
    k, w = p[13], p[14]
    hor, ver = orbit_semi_axes(H, T, DEPTH, Z)
    z0 = Z - ver  # theta = 0: the parcel is at the top of its orbit around Z
    _, u0, w0, _, _, _ = kinematics(0.1, k, w, DEPTH, cfg.rho_water, 9.81, 0.0, z0, 0.0)
    x = np.array([z0, w0, 0.0, u0])
    zs, xs = [], []
    n = int(12 * T / 0.0125)
    for i in range(n):
        rk4_step(i * 0.0125, x, 0.0, p, 0.0125)
        zs.append(x[0])
        xs.append(x[2])
    zs, xs = np.array(zs), np.array(xs)
    assert (zs.max() - zs.min()) / 2 == pytest.approx(ver, rel=0.03)
    t = np.arange(1, n + 1) * 0.0125
    basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t), t])
    cx = np.linalg.lstsq(basis, xs, rcond=None)[0]
    assert np.hypot(cx[0], cx[1]) == pytest.approx(hor, rel=0.03)
    drift = cx[3]
    # Stokes drift, finite depth: a^2 w k cosh(2k(h+z)) / (2 sinh^2 kh) ~ 31 mm/s
    stokes = 0.01 * w * k * math.cosh(2 * k * (DEPTH - Z)) / (2 * math.sinh(k * DEPTH) ** 2)
    assert drift == pytest.approx(stokes, rel=0.15)
