"""Motor energy E = ∫γ̇² dt (eq. 22) on γ = Γ sin ωt."""

import numpy as np
import pytest

from ada_ground.control.hardware import STEP_DEG
from analysis.energy import (
    COMMON_RATE_HZ,
    GEAR_RATIO,
    integral_rate_squared,
    motor_energy,
    rate_limited_share,
)


@pytest.mark.parametrize("gamma_amp,freq_hz,periods", [(0.5, 0.4, 20), (1.0, 1 / 30, 2),
                                                       (0.2, 2.0, 50)])
def test_sine_energy_is_gamma2_omega2_t_over_2(gamma_amp, freq_hz, periods):
    t_end = periods / freq_hz
    t = np.arange(int(round(t_end * 40)) + 1) / 40.0
    w = 2 * np.pi * freq_hz
    expected = gamma_amp**2 * w**2 * t_end / 2
    assert integral_rate_squared(t, gamma_amp * np.sin(w * t)) == pytest.approx(expected, rel=0.01)


def test_motor_angle_is_256_times_gear_angle_in_radians_at_the_common_2_hz():
    t = np.arange(2561) / 40.0
    gear_deg = 20.0 * np.sin(2 * np.pi * 0.25 * t)
    e = motor_energy(t, gear_deg)
    gear_rad = np.deg2rad(20.0)
    w, dt = 2 * np.pi * 0.25, 0.5
    # forward differences over 0.5 s see the sine's rate times sinc(ω dt / 2)
    expected_gear = gear_rad**2 * w**2 * 64.0 / 2 * (np.sin(w * dt / 2) / (w * dt / 2)) ** 2
    assert e.e_gear_rad2_s == pytest.approx(expected_gear, rel=0.01)
    assert e.e_motor_rad2_s == pytest.approx(GEAR_RATIO**2 * e.e_gear_rad2_s, rel=1e-12)
    assert e.rate_hz == pytest.approx(COMMON_RATE_HZ) and e.duration_s == pytest.approx(64.0)
    assert e.source_rate_hz == pytest.approx(40.0)
    loop = GEAR_RATIO**2 * gear_rad**2 * w**2 * 64.0 / 2
    assert e.e_loop_motor_rad2_s == pytest.approx(loop, rel=0.01)


def test_one_dive_one_energy_from_its_2_hz_and_40_hz_logs():
    """A stepper that chatters: its 40 Hz and 2 Hz logs give one E at the common rate,
    while the every-loop E (its own name) is 10× larger."""
    rng = np.random.default_rng(3)
    t = np.arange(2560) / 40.0
    count = 4900 + np.cumsum(rng.choice([-63, 0, 63], size=2560)) // 2
    gear_deg = count * STEP_DEG - 57.5
    e40 = motor_energy(t, gear_deg)
    e2 = motor_energy(t[::20], gear_deg[::20])  # the EEPROM records: every 20th loop
    assert e40.e_motor_rad2_s == pytest.approx(e2.e_motor_rad2_s, rel=1e-12)
    assert e40.rate_hz == e2.rate_hz == COMMON_RATE_HZ
    assert np.isnan(e2.e_loop_motor_rad2_s)
    assert e40.e_loop_motor_rad2_s > 10 * e40.e_motor_rad2_s


def test_rate_limited_share_counts_loops_with_the_whole_budget():
    t = np.arange(401) / 40.0
    steps = np.where(np.arange(400) % 4 == 0, 62, 10)  # a quarter of the loops at 62
    gear = np.concatenate([[0.0], np.cumsum(steps) * STEP_DEG])
    assert rate_limited_share(t, gear, 2500.0) == pytest.approx(0.25)
    assert np.isnan(rate_limited_share(t[::20], gear[::20], 2500.0))


def test_resting_membrane_costs_nothing():
    t = np.arange(100) / 40.0
    assert motor_energy(t, np.full(100, 12.5)).e_motor_rad2_s == 0.0
