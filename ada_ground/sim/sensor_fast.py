"""The pressure reading the kernels use: MS5803-01BA noise by OSR and 0.01 mbar steps.

RMS noise by oversampling ratio (physics-notes.md, MS5611-family figures): OSR 256:
0.065 mbar, 512: 0.042, 1024: 0.027, 2048: 0.018, 4096: 0.012. The first-order
compensation outputs P in 0.01 mbar, so the reading is quantised to 1 Pa. The raw
D1/D2/PROM path is ``ada_ground.sim.ms5803`` (used by :class:`SimAgent` when asked).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ada_ground.sim.noise import normal

NOISE_MBAR_BY_OSR: dict[int, float] = {256: 0.065, 512: 0.042, 1024: 0.027, 2048: 0.018,
                                       4096: 0.012}


def noise_pa(osr: int) -> float:
    """RMS pressure noise [Pa] at oversampling ratio ``osr``."""
    return NOISE_MBAR_BY_OSR[int(osr)] * 100.0


@njit(cache=True)
def read_pressure_pa(p_true_pa: float, sigma_pa: float, rng: np.ndarray) -> float:
    """One reading [Pa]: true pressure + Gaussian noise, rounded to 1 Pa (0.01 mbar)."""
    if sigma_pa > 0.0:
        p_true_pa += sigma_pa * normal(rng)
    return float(round(p_true_pa))
