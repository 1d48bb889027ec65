"""The simulated firmware's 40 Hz loop together with one step of the plant.

:func:`tick` is the one loop both the real-time :class:`~ada_ground.sim.agent.SimAgent`
and the batch runner execute: read the pressure, turn it into depth the way the
personality does, run :func:`ada_ground.control.loop.control_loop` (while diving), the
homing or surfacing motion (otherwise), move the stepper, advance the plant by 25 ms.
It writes one row of the record layout ``R_*``.

Depth from pressure: ada-affl-2017 ``z = 10 (P - p0) / 1000`` with P in mbar (1 mbar
taken as 1 cm, firmware-facts.md); paper ``z = (P - p0) / (rho g)`` with the model
rho and g. Both in float32, as the MCU holds them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ada_ground.control import gains
from ada_ground.control.hardware import DT_S, STEP_DEG
from ada_ground.control.law import O_ALPHA, O_DHAT, O_SIGMA, O_ZD, O_ZDDOT, O_ZDOT
from ada_ground.control.loop import control_loop
from ada_ground.control.personality import AFFL_2017
from ada_ground.control.stepping import step_budget
from ada_ground.sim import plant as plant_model
from ada_ground.sim.actuator import COUNT, POS, homing_steps, move, surfacing_steps, volume_of_pos
from ada_ground.sim.sensor_fast import read_pressure_pa

# modes of the loop (the dive state machine maps onto these)
M_HELD = 0  # before the dive: the experimenter holds the agent at z0, motor idle
M_HOMING = 1  # held; the motor homes (end switch, then 4900 steps)
M_DIVING = 2  # the control law runs
M_SURFACING = 3  # free; the motor drives to count 9000
M_FREE = 4  # free; motor idle (surfaced)

# one record row
R_T = 0  # plant time [s]
R_Z = 1  # true depth [m]
R_W = 2  # true vertical velocity [m/s]
R_X = 3  # horizontal position [m]
R_U = 4  # horizontal velocity [m/s]
R_WF = 5  # water vertical velocity at the agent [m/s]
R_UF = 6  # water horizontal velocity [m/s]
R_P = 7  # pressure reading [Pa]
R_ZM = 8  # depth as the firmware computed it [m] (float32 value)
R_ZDOT = 9
R_ZDDOT = 10
R_ZD = 11
R_SIGMA = 12
R_DHAT = 13  # paper convention [N/s]
R_ALPHA = 14  # commanded angle [deg]
R_GAMMA = 15  # firmware's gear angle after this loop's steps [deg] (what it logs)
R_DW = 16  # true vertical acceleration at the loop start, with this loop's volume [m/s^2]
R_VOL = 17  # membrane volume during the loop [m^3]
R_STEPS = 18
REC_SIZE = 19


@njit(cache=True)
def depth_from_pressure(pers: int, p_pa: float, p0_pa: float, p64: np.ndarray) -> float:
    """The firmware's depth [m] (a float32 value) from readings in Pa."""
    f = np.float32
    if pers == AFFL_2017:
        pm = f(p_pa / 100.0)
        p0 = f(p0_pa / 100.0)
        return float(f(10.0) * (pm - p0) / f(1000.0))
    return float((f(p_pa) - f(p0_pa)) / (f(p64[gains.RHO]) * f(9.81)))


@njit(cache=True)
def tick(mode: int, pers: int, k_loop: int, t_s: float, x: np.ndarray, act: np.ndarray,
         cs64: np.ndarray, cs32: np.ndarray, psi64: np.ndarray, psi32: np.ndarray,
         out: np.ndarray, p64: np.ndarray, p32: np.ndarray, pv: np.ndarray,
         rng: np.ndarray, p0_pa: float, rec: np.ndarray, p_read_pa: float = -1.0) -> None:
    """One 25 ms loop at plant time ``t_s`` (dive loop index ``k_loop`` while diving).

    ``p_read_pa`` >= 0 is a reading made outside (the SimAgent's raw D1/D2 path);
    otherwise the kernel reads the sensor itself (:mod:`ada_ground.sim.sensor_fast`)."""
    z0, w0, x0, u0 = x[0], x[1], x[2], x[3]  # the state at the start of the loop
    if p_read_pa >= 0.0:
        p_pa = p_read_pa
    else:
        p_gauge = plant_model.gauge_pressure_pa(t_s, z0, x0, pv)
        p_pa = read_pressure_pa(pv[plant_model.P_ATM] + p_gauge, pv[plant_model.NOISE_PA], rng)
    budget = step_budget(k_loop, p64[gains.STEP_RATE], DT_S)
    steps = 0
    z_m = 0.0
    if mode == M_DIVING:
        z_m = depth_from_pressure(pers, p_pa, p0_pa, p64)
        steps = control_loop(pers, cs64, cs32, p64, p32, z_m, k_loop, int(act[COUNT]),
                             psi64, psi32, out)
    elif mode == M_HOMING:
        steps = homing_steps(act, budget)
    elif mode == M_SURFACING:
        steps = surfacing_steps(act, budget)
    v0 = volume_of_pos(act[POS])
    move(act, steps)
    vol = 0.5 * (v0 + volume_of_pos(act[POS]))  # the steps spread over the period
    if mode == M_HELD or mode == M_HOMING:
        dw, wf, uf = 0.0, 0.0, 0.0
        x[0] = pv[plant_model.Z0]
        x[1] = 0.0
        x[3] = 0.0
    else:
        dw, wf, uf = plant_model.rk4_step(t_s, x, vol, pv, DT_S)
    rec[R_T] = t_s
    rec[R_Z] = z0
    rec[R_W] = w0
    rec[R_X] = x0
    rec[R_U] = u0
    rec[R_WF] = wf
    rec[R_UF] = uf
    rec[R_P] = p_pa
    rec[R_ZM] = z_m
    rec[R_ZDOT] = out[O_ZDOT]
    rec[R_ZDDOT] = out[O_ZDDOT]
    rec[R_ZD] = out[O_ZD]
    rec[R_SIGMA] = out[O_SIGMA]
    rec[R_DHAT] = out[O_DHAT]
    rec[R_ALPHA] = out[O_ALPHA]
    rec[R_GAMMA] = act[COUNT] * STEP_DEG - 57.5
    rec[R_DW] = dw
    rec[R_VOL] = vol
    rec[R_STEPS] = steps
