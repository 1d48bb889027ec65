"""A whole dive as one kernel, and N of them in parallel: the batch runner's engine.

:func:`run_dive` is the sequence the SimAgent goes through after ``start_dive``
(the agent held at z0, motor homed, p0 read, then n loops of :func:`tick`); the batch
calls it once per trial with ``prange``. Trial i depends only on (params, plant row i,
rng state i), so results do not depend on the thread schedule.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ada_ground.control.hardware import DT_S, HOME_COUNT
from ada_ground.control.law import CS_SIZE, OUT_SIZE
from ada_ground.sim import plant as plant_model
from ada_ground.sim.actuator import ACT_SIZE
from ada_ground.sim.firmware import M_DIVING, REC_SIZE, tick
from ada_ground.sim.sensor_fast import read_pressure_pa


@njit(cache=True)
def run_dive(pers: int, p64: np.ndarray, p32: np.ndarray, pv: np.ndarray, rng: np.ndarray,
             n_loops: int, rec: np.ndarray) -> None:
    """Fill ``rec`` (n_loops, REC_SIZE) with one dive from the homed, held start."""
    x = np.zeros(4)
    x[0] = pv[plant_model.Z0]
    act = np.zeros(ACT_SIZE, dtype=np.int64)
    act[0] = HOME_COUNT
    act[1] = HOME_COUNT
    act[2] = 2
    cs64 = np.zeros(CS_SIZE)
    cs32 = np.zeros(CS_SIZE, dtype=np.float32)
    psi64 = np.zeros(15)
    psi32 = np.zeros(15, dtype=np.float32)
    out = np.zeros(OUT_SIZE)
    p0 = read_pressure_pa(pv[plant_model.P_ATM] + plant_model.gauge_pressure_pa(0.0, x[0], 0.0, pv),
                          pv[plant_model.NOISE_PA], rng)
    for k in range(n_loops):
        tick(M_DIVING, pers, k, k * DT_S, x, act, cs64, cs32, psi64, psi32, out, p64, p32,
             pv, rng, p0, rec[k])


@njit(cache=True, parallel=True)
def run_batch(pers: int, p64: np.ndarray, p32: np.ndarray, pv: np.ndarray,
              rng: np.ndarray, n_loops: int) -> np.ndarray:
    """(N, n_loops, REC_SIZE) records for N trials: plant rows pv[i], rng states rng[i]."""
    n = pv.shape[0]
    rec = np.empty((n, n_loops, REC_SIZE))  # every cell is written by tick; first touch in parallel
    for i in prange(n):
        run_dive(pers, p64, p32, pv[i], rng[i], n_loops, rec[i])
    return rec
