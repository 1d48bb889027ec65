"""The simulator's side of one SITL loop, compiled: plant, rack volume, MS5803 counts.

Per 40 Hz loop the SitlAgent calls :func:`sensor` (the counts of the plant now), the
firmware library's ``sitl_step``, then :func:`advance` (the plant over that loop).

The plant step is exactly :func:`ada_ground.sim.firmware.tick`'s (held at z0 before the
dive, else RK4 with the membrane volume averaged over the loop's steps), the counts are
:func:`ada_ground.sim.ms5803.read`'s (true pressure and temperature plus the same Gaussian
draws, inverted through the PROM; ``tests/test_sitl_sensor.py`` checks every count
against it), so a SimAgent(raw_sensor=True) and the SITL see the same numbers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ada_ground.control.hardware import DT_S
from ada_ground.sim import plant as PL
from ada_ground.sim.actuator import volume_of_pos
from ada_ground.sim.ms5803 import ADC_MAX, NOISE_RMS_PA, OSRS, TEMP_NOISE_RMS_C

MODE_HELD, MODE_HOMING = 0, 1  # firmware Mode values in which the agent is held at z0
NOISE_BLOCK = 4096  # Gaussian draws taken from the generator at once (pairs: p, T)


def noise_table() -> np.ndarray:
    """(osr, sigma_p_pa, sigma_t_c) rows for the kernel."""
    return np.array([(o, NOISE_RMS_PA[o], TEMP_NOISE_RMS_C[o]) for o in OSRS])


@njit(cache=True)
def _terms(d2: int, c: np.ndarray) -> tuple[int, int]:
    """OFF and SENS after second-order compensation (ms5803._terms for one D2)."""
    dt = d2 - (c[5] << 8)
    temp = 2000 + ((dt * c[6]) >> 23)
    off = (c[2] << 16) + ((c[4] * dt) >> 7)
    sens = (c[1] << 15) + ((c[3] * dt) >> 8)
    off2 = 0
    sens2 = 0
    if temp < 2000:
        d = (temp - 2000) ** 2
        off2 = 3 * d
        sens2 = (7 * d) >> 3
    if temp < -1500:
        sens2 += 2 * (temp + 1500) ** 2
    if temp > 4500:
        sens2 -= ((temp - 4500) ** 2) >> 3
    return off - off2, sens - sens2


@njit(cache=True)
def counts(p_pa: float, t_c: float, c: np.ndarray) -> tuple[int, int]:
    """ms5803.counts for one (pressure, temperature), second order, clipped to the ADC."""
    a = c[6] / 2.0**23
    t100 = t_c * 100.0 + 0.5
    if t100 < 2000.0:
        disc = a * a + 4.0 * max(2000.0 - t100, 0.0) / 2.0**31
        dt = 2.0**30 * (a - math.sqrt(disc))
    else:
        dt = (t100 - 2000.0) / a
    d2 = int(min(max(np.rint((c[5] << 8) + dt), 0.0), float(ADC_MAX)))
    off, sens = _terms(d2, c)
    sens_f = max(float(sens), 1.0)
    d1_real = ((p_pa + 0.5) * 2.0**15 + float(off)) * 2.0**21 / sens_f
    d1 = int(min(max(np.rint(d1_real), 0.0), float(ADC_MAX)))
    return d1, d2


@njit(cache=True)
def advance(t_s: float, x: np.ndarray, pv: np.ndarray, mode: int, pos_start: int,
            pos_end: int) -> float:
    """The plant over the loop at ``t_s`` just run (mode, rack from pos_start to pos_end);
    returns the next loop's t_s."""
    if mode == MODE_HELD or mode == MODE_HOMING:
        x[0] = pv[PL.Z0]
        x[1] = 0.0
        x[3] = 0.0
    else:
        vol = 0.5 * (volume_of_pos(pos_start) + volume_of_pos(pos_end))
        PL.rk4_step(t_s, x, vol, pv, DT_S)
    return t_s + DT_S


@njit(cache=True)
def sensor(t_s: float, x: np.ndarray, pv: np.ndarray, temp_c: float, sigma_p: float,
           sigma_t: float, n_p: float, n_t: float, prom: np.ndarray) -> tuple[int, int]:
    """The counts a read at ``t_s`` gives (ms5803.read with the draws n_p, n_t)."""
    p = pv[PL.P_ATM] + PL.gauge_pressure_pa(t_s, x[0], x[2], pv)
    return counts(p + sigma_p * n_p, temp_c + sigma_t * n_t, prom)
