"""The plant against hand-computed physics: added mass, terminal velocity, compressibility
instability, the surface and the bottom; and the fast sensor path against the MS5803 model."""

import math

import numpy as np
import pytest

from ada_ground.sim import ms5803
from ada_ground.sim.noise import seed_state
from ada_ground.sim.plant import (
    PlantConfig,
    dynamics,
    forces,
    rk4_step,
    submerged_fraction,
    terminal_velocity,
)
from ada_ground.sim.sensor_fast import read_pressure_pa

STILL = PlantConfig(kappa_hull_1_pa=0.0, kappa_water_1_pa=0.0, trim_cm3=0.0,
                    water_depth_m=100.0)


def _vec(cfg: PlantConfig) -> np.ndarray:
    return cfg.to_vector(0.0)


def test_added_mass_acceleration_from_rest() -> None:
    """At rest, 2 cm^3 heavy: a = rho g dV / (m + Ca rho V) (drag is zero at w = 0)."""
    p = _vec(STILL)
    dv = -2e-6
    a = dynamics(0.0, np.array([0.5, 0.0, 0.0, 0.0]), dv, p)[1]
    v = STILL.mass_kg / STILL.rho_water + dv
    want = STILL.rho_water * 9.81 * 2e-6 / (STILL.mass_kg + 0.5 * STILL.rho_water * v)
    assert a == pytest.approx(want, rel=1e-12)
    assert want == pytest.approx(0.0350, abs=5e-4)  # 49 % added mass: ~2/3 of m-only 0.052


def test_terminal_velocity() -> None:
    """2 cm^3 heavy sphere, Cd 0.47: v = sqrt(2 g dV / (Cd A)) = 0.116 m/s (within 0.1 %)."""
    p = _vec(STILL)
    x = np.array([0.5, 0.0, 0.0, 0.0])
    for k in range(1200):  # 30 s
        rk4_step(k * 0.025, x, -2e-6, p, 0.025)
    hand = math.sqrt(2 * 9.81 * 2e-6 / (0.47 * 6.19e-3))
    assert hand == pytest.approx(0.116, abs=1e-3)
    assert x[1] == pytest.approx(hand, rel=1e-3)
    assert terminal_velocity(STILL, -2e-6) == pytest.approx(hand, rel=1e-12)


def test_compressible_hull_diverges_at_hand_rate() -> None:
    """kappa_hull > kappa_water: equilibrium unstable, growth sqrt((rho g)^2 dk V / m_eff)."""
    cfg = PlantConfig(drag_coef=0.0, trim_cm3=0.0, water_depth_m=100.0)
    p = _vec(cfg)
    x = np.array([0.5 + 0.001, 0.0, 0.0, 0.0])  # 1 mm below the neutral depth 0.5 m
    # the membrane re-trims so that 0.5 m is neutral (first order in kappa p)
    u = ((cfg.kappa_hull_1_pa - cfg.kappa_water_1_pa) * cfg.mass_kg / cfg.rho_water
         * cfg.rho_water * 9.81 * 0.5)
    rate_hand = math.sqrt((cfg.rho_water * 9.81) ** 2 * (cfg.kappa_hull_1_pa - cfg.kappa_water_1_pa)
                          * (cfg.mass_kg / cfg.rho_water)
                          / (cfg.mass_kg * (1 + cfg.added_mass_coef)))
    assert rate_hand == pytest.approx(0.017, abs=0.002)  # physics-notes: ~0.02 1/s
    z = []
    for k in range(4000):  # 100 s
        rk4_step(k * 0.025, x, u, p, 0.025)
        z.append(x[0] - 0.5)
    z = np.array(z)
    t = np.arange(1, 4001) * 0.025
    # z(t) = z0 cosh(r t) for a start at rest: fit r from the last 50 s
    sel = t > 50
    r = np.arccosh(z[sel] / 0.001) / t[sel]
    assert np.median(r) == pytest.approx(rate_hand, rel=0.03)


def test_surface_cannot_fly_and_floats_half_out() -> None:
    p = _vec(STILL)
    a = dynamics(0.0, np.array([-0.2, 0.0, 0.0, 0.0]), 0.0, p)[1]
    assert a == pytest.approx(9.81)  # out of the water it falls
    assert submerged_fraction(0.0444, 0.0) == pytest.approx(0.5)
    assert submerged_fraction(0.0444, 0.0444) == 1.0
    assert submerged_fraction(0.0444, -0.0444) == 0.0
    # 10 cm^3 light: floats where the submerged fraction equals m / (rho V)
    # (the heave at the surface is lightly damped: only drag, no wave radiation, so average)
    x = np.array([0.2, 0.0, 0.0, 0.0])
    fr = []
    for k in range(4800):
        rk4_step(k * 0.025, x, 10e-6, p, 0.025)
        if k >= 2400:
            fr.append(submerged_fraction(0.0444, x[0]))
    v = STILL.mass_kg / STILL.rho_water + 10e-6
    assert np.mean(fr) == pytest.approx(STILL.mass_kg / (STILL.rho_water * v), abs=3e-3)


def test_tank_bottom_stops_the_agent() -> None:
    cfg = PlantConfig(water_depth_m=0.5, kappa_hull_1_pa=0.0)
    p = _vec(cfg)
    x = np.array([0.3, 0.0, 0.0, 0.0])
    for k in range(800):
        rk4_step(k * 0.025, x, -4.9e-6, p, 0.025)
    assert x[0] == pytest.approx(0.5 - 0.0444)
    assert x[1] == 0.0


def test_gauge_pressure_is_hydrostatic() -> None:
    p = _vec(STILL)
    pg = forces(0.0, 0.25, 0.0, 0.0, 0.0, 0.0, p)[4]
    assert pg == pytest.approx(998.2 * 9.81 * 0.25)


def test_fast_sensor_equals_the_raw_ms5803_path() -> None:
    """The kernels' reading (noise-free) is exactly compensate(counts(p)) of the raw path."""
    rng = np.random.default_rng(3)
    p_true = rng.uniform(95_000, 130_000, 300)
    state = np.array([seed_state(0, 0)], dtype=np.uint64)
    fast = np.array([read_pressure_pa(p, 0.0, state) for p in p_true])
    d1, d2 = ms5803.counts(p_true, np.full_like(p_true, 20.0))
    raw, _ = ms5803.compensate(d1, d2)
    np.testing.assert_array_equal(fast, raw)


def test_sensor_noise_rms_matches_osr_table() -> None:
    state = np.array([seed_state(5, 0)], dtype=np.uint64)
    sigma = ms5803.noise_rms_pa(4096)
    r = np.array([read_pressure_pa(101325.0, sigma, state) for _ in range(20000)])
    assert np.std(r) == pytest.approx(math.hypot(sigma, 1 / math.sqrt(12)), rel=0.05)
    assert abs(np.mean(r) - 101325.0) < 0.05
