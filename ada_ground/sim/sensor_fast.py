"""The pressure reading the kernels use: the MS5803-01BA's noise and its 1 Pa output step.

The noise figures are :mod:`ada_ground.sim.ms5803`'s (RMS by oversampling ratio); the
output is the compensated P in 0.01 mbar = 1 Pa, rounded as ``floor(p + 0.5)``. That is
what the raw path (``ms5803.compensate(ms5803.counts(p, t))``) returns for the same
noisy p, so the kernels skip the D1/D2 round trip (tests check the equality).

Noise as on a robot (docs/simulator.md, "Sensor"), three plant figures:

* level ``noise_pa`` (default: the datasheet's RMS for SENS_OSR, times ``noise_scale``);
* colour ``noise_corr_s``: 0 = white (the datasheet); > 0 = first-order (AR(1)) noise
  with that correlation time and the same RMS, n_k = a n_{k-1} + sqrt(1 - a²) w_k,
  a = exp(-dt/τ) (slow drifts: temperature, a wandering supply);
* ``motor_noise_pa``: extra white noise of that RMS times the share of the previous
  loop's step budget the motor used (supply and ground ripple of the stepper driver on
  the next conversion; 0 when the motor rested).

With the defaults (white, no motor term) one normal is drawn per reading, exactly as
before, so the default dives do not change.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ada_ground.sim import plant as plant_model
from ada_ground.sim.ms5803 import noise_rms_pa
from ada_ground.sim.noise import normal

# sensor state (float64 array, one per trial)
SN_AR = 0  # AR(1) noise state (unit variance)
SN_STEP = 1  # share of the previous loop's step budget the motor used, 0 .. 1
SN_INIT = 2  # 1 once the AR state holds a stationary draw
SN_SIZE = 3


def noise_pa(osr: int) -> float:
    """RMS pressure noise [Pa] at oversampling ratio ``osr`` (ms5803's table)."""
    return noise_rms_pa(int(osr))


def new_sensor_state() -> np.ndarray:
    """A fresh sensor state (AR noise drawn at the first reading)."""
    return np.zeros(SN_SIZE)


@njit(cache=True)
def read_pressure_pa(p_true_pa: float, sigma_pa: float, rng: np.ndarray) -> float:
    """One reading [Pa]: true pressure + white Gaussian noise, to the 1 Pa output step."""
    if sigma_pa > 0.0:
        p_true_pa += sigma_pa * normal(rng)
    return float(math.floor(p_true_pa + 0.5))


@njit(cache=True)
def read_sensor_pa(p_true_pa: float, pv: np.ndarray, rng: np.ndarray, sn: np.ndarray,
                   dt_s: float) -> float:
    """One reading [Pa] with the plant's noise level and colour (module doc)."""
    sigma = pv[plant_model.NOISE_PA]
    tau = pv[plant_model.NOISE_CORR_S]
    motor = pv[plant_model.NOISE_MOTOR_PA]
    if tau <= 0.0 and motor <= 0.0:
        return read_pressure_pa(p_true_pa, sigma, rng)
    p = p_true_pa
    if sigma > 0.0:
        if tau > 0.0:
            a = math.exp(-dt_s / tau)
            if sn[SN_INIT] == 0.0:
                sn[SN_AR] = normal(rng)
                sn[SN_INIT] = 1.0
            else:
                sn[SN_AR] = a * sn[SN_AR] + math.sqrt(1.0 - a * a) * normal(rng)
            p += sigma * sn[SN_AR]
        else:
            p += sigma * normal(rng)
    if motor > 0.0 and sn[SN_STEP] > 0.0:
        p += motor * sn[SN_STEP] * normal(rng)
    return float(math.floor(p + 0.5))
