"""The pressure reading the kernels use: the MS5803-01BA's noise and its 1 Pa output step.

The noise figures are :mod:`ada_ground.sim.ms5803`'s (RMS by oversampling ratio); the
output is the compensated P in 0.01 mbar = 1 Pa, rounded as ``floor(p + 0.5)``. That is
what the raw path (``ms5803.compensate(ms5803.counts(p, t))``) returns for the same
noisy p, so the kernels skip the D1/D2 round trip (tests check the equality).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ada_ground.sim.ms5803 import noise_rms_pa
from ada_ground.sim.noise import normal


def noise_pa(osr: int) -> float:
    """RMS pressure noise [Pa] at oversampling ratio ``osr`` (ms5803's table)."""
    return noise_rms_pa(int(osr))


@njit(cache=True)
def read_pressure_pa(p_true_pa: float, sigma_pa: float, rng: np.ndarray) -> float:
    """One reading [Pa]: true pressure + Gaussian noise, to the 1 Pa output step."""
    if sigma_pa > 0.0:
        p_true_pa += sigma_pa * normal(rng)
    return float(math.floor(p_true_pa + 0.5))
