"""Motor energy E = ∫γ̇² dt (eq. 22) on γ = Γ sin ωt."""

import numpy as np
import pytest

from analysis.energy import GEAR_RATIO, integral_rate_squared, motor_energy


@pytest.mark.parametrize("gamma_amp,freq_hz,periods", [(0.5, 0.4, 20), (1.0, 1 / 30, 2),
                                                       (0.2, 2.0, 50)])
def test_sine_energy_is_gamma2_omega2_t_over_2(gamma_amp, freq_hz, periods):
    t_end = periods / freq_hz
    t = np.arange(int(round(t_end * 40)) + 1) / 40.0
    w = 2 * np.pi * freq_hz
    expected = gamma_amp**2 * w**2 * t_end / 2
    assert integral_rate_squared(t, gamma_amp * np.sin(w * t)) == pytest.approx(expected, rel=0.01)


def test_motor_angle_is_256_times_gear_angle_in_radians():
    t = np.arange(2561) / 40.0
    gear_deg = 20.0 * np.sin(2 * np.pi * 0.25 * t)
    e = motor_energy(t, gear_deg)
    gear_rad = np.deg2rad(20.0)
    expected_gear = gear_rad**2 * (2 * np.pi * 0.25) ** 2 * 64.0 / 2
    assert e.e_gear_rad2_s == pytest.approx(expected_gear, rel=0.01)
    assert e.e_motor_rad2_s == pytest.approx(GEAR_RATIO**2 * e.e_gear_rad2_s, rel=1e-12)
    assert e.rate_hz == pytest.approx(40.0) and e.duration_s == pytest.approx(64.0)


def test_resting_membrane_costs_nothing():
    t = np.arange(100) / 40.0
    assert motor_energy(t, np.full(100, 12.5)).e_motor_rad2_s == 0.0
