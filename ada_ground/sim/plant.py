"""The vertical (and horizontal) dynamics of ADA in the tank: a pure ``dynamics(t, x, u, p)``.

State x = [z, w, x_h, u_h] (depth down [m], its rate [m/s], horizontal position [m] and
velocity [m/s]); input u = membrane volume [m^3] (positive = more buoyant). Morison form
with the velocity relative to the water (physics-notes.md):

    (m + Ca rho V) w' = (1 + Ca) rho V a_f + (m - rho V) g - 1/2 rho Cd A |w - w_f| (w - w_f)

V = f_sub (V_n + trim + u - kappa_hull V_n p_gauge) with V_n = m / rho the neutral
volume, rho = rho_w (1 + kappa_w p_gauge), f_sub the submerged fraction of the
equivalent sphere below the local free surface (the agent cannot fly), and the
tank bottom a hard stop at z = h - R. The same form acts horizontally without gravity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from ada_ground.sim.waves import kinematics, ramp, wave_number

# plant vector layout
MASS = 0
RHO_W = 1
TRIM = 2
CA = 3
CD = 4
AREA = 5
RADIUS = 6
KAPPA_H = 7
KAPPA_W = 8
DEPTH = 9
G = 10
P_ATM = 11
WAVE_A = 12
WAVE_K = 13
WAVE_OMEGA = 14
Z0 = 15
TEMP_C = 16
NOISE_PA = 17
WAVE_T0 = 18
NOISE_CORR_S = 19
NOISE_MOTOR_PA = 20
SIZE = 21


@dataclass(frozen=True, slots=True)
class PlantConfig:
    """Plant figures; each field's metadata holds (min, max, unit, source)."""

    mass_kg: float = 0.37577
    rho_water: float = 998.2
    trim_cm3: float = 0.3
    added_mass_coef: float = 0.5
    drag_coef: float = 0.47
    frontal_area_m2: float = 6.19e-3
    radius_m: float = 0.0444
    kappa_hull_1_pa: float = 5e-9
    kappa_water_1_pa: float = 4.6e-10
    water_depth_m: float = 1.0
    g_m_s2: float = 9.81
    p_atm_pa: float = 101325.0
    wave_height_m: float = 0.0
    wave_period_s: float = 1.5
    wave_start_s: float = 0.0
    z0_m: float = 0.0
    temperature_c: float = 20.0
    noise_pa: float | None = None  # None: from SENS_OSR (MS5803 table)
    noise_scale: float = 1.0  # multiplies the RMS above (2..6: a motor on the same supply)
    noise_corr_s: float = 0.0  # 0: white; > 0: AR(1) noise with this correlation time
    motor_noise_pa: float = 0.0  # extra RMS while the motor steps (sensor_fast.py)

    def to_vector(self, noise_pa: float) -> np.ndarray:
        """The float64 vector the kernels read (layout constants above)."""
        v = np.zeros(SIZE)
        v[MASS] = self.mass_kg
        v[RHO_W] = self.rho_water
        v[TRIM] = self.trim_cm3 * 1e-6
        v[CA] = self.added_mass_coef
        v[CD] = self.drag_coef
        v[AREA] = self.frontal_area_m2
        v[RADIUS] = self.radius_m
        v[KAPPA_H] = self.kappa_hull_1_pa
        v[KAPPA_W] = self.kappa_water_1_pa
        v[DEPTH] = self.water_depth_m
        v[G] = self.g_m_s2
        v[P_ATM] = self.p_atm_pa
        v[WAVE_A] = self.wave_height_m / 2.0
        if self.wave_height_m > 0.0:
            k = wave_number(self.wave_period_s, self.water_depth_m, self.g_m_s2)
            v[WAVE_K] = k
            v[WAVE_OMEGA] = 2.0 * math.pi / self.wave_period_s
        v[WAVE_T0] = self.wave_start_s
        v[Z0] = self.z0_m
        v[TEMP_C] = self.temperature_c
        v[NOISE_PA] = (noise_pa if self.noise_pa is None else self.noise_pa) * self.noise_scale
        v[NOISE_CORR_S] = self.noise_corr_s
        v[NOISE_MOTOR_PA] = self.motor_noise_pa
        return v


# allowed ranges for plan files: name -> (min, max, unit, source)
RANGES: dict[str, tuple[float, float, str, str]] = {
    "mass_kg": (0.05, 5.0, "kg", "firmware m_K"),
    "rho_water": (990.0, 1030.0, "kg/m^3", "fresh water at 20 C"),
    "trim_cm3": (-10.0, 10.0, "cm^3", "physics-notes: a fraction of a cm^3 from neutral"),
    "added_mass_coef": (0.0, 1.0, "", "sphere 0.5 (physics-notes)"),
    "drag_coef": (0.0, 2.0, "", "sphere 0.47 (physics-notes)"),
    "frontal_area_m2": (1e-4, 0.1, "m^2", "equivalent sphere D = 88.8 mm"),
    "radius_m": (0.01, 0.2, "m", "equivalent sphere"),
    "kappa_hull_1_pa": (0.0, 1e-7, "1/Pa", "3 mm printed shell (physics-notes)"),
    "kappa_water_1_pa": (0.0, 1e-8, "1/Pa", "water"),
    "water_depth_m": (0.2, 100.0, "m", "wave tank, 1 m"),
    "g_m_s2": (9.7, 9.9, "m/s^2", "standard"),
    "p_atm_pa": (90000.0, 110000.0, "Pa", "standard atmosphere"),
    "wave_height_m": (0.0, 1.0, "m", "paper: 0.20 m"),
    "wave_period_s": (0.3, 20.0, "s", "paper: 1.5 s"),
    "wave_start_s": (0.0, 3600.0, "s", "when the wave train arrives (ramp over 3 periods)"),
    "z0_m": (-0.05, 10.0, "m", "held at the surface before the dive"),
    "temperature_c": (0.0, 40.0, "C", "tank water"),
    "noise_pa": (0.0, 100.0, "Pa", "MS5803 RMS noise by OSR"),
    "noise_scale": (0.0, 100.0, "", "datasheet = 1; a motor on the same supply: 2..6"),
    "noise_corr_s": (0.0, 60.0, "s", "0 = white (datasheet); AR(1) correlation time"),
    "motor_noise_pa": (0.0, 100.0, "Pa", "stepper supply ripple on the next conversion"),
}
assert set(RANGES) == {f.name for f in fields(PlantConfig)}


@njit(cache=True, fastmath=True)
def _amplitude(t_s: float, p: np.ndarray) -> float:
    if p[WAVE_A] == 0.0:
        return 0.0
    return p[WAVE_A] * ramp(t_s, p[WAVE_T0], 2.0 * math.pi / p[WAVE_OMEGA])


@njit(cache=True, fastmath=True)
def submerged_fraction(r: float, depth_below_surface_m: float) -> float:
    """Volume fraction of a sphere of radius r whose centre is that deep (cap formula)."""
    hc = r + depth_below_surface_m
    if hc <= 0.0:
        return 0.0
    if hc >= 2.0 * r:
        return 1.0
    return hc * hc * (3.0 * r - hc) / (4.0 * r * r * r)


@njit(cache=True, fastmath=True)
def forces(t_s: float, z: float, w: float, xh: float, uh: float, u_m3: float, p: np.ndarray
           ) -> tuple[float, float, float, float, float, float]:
    """(w', u_h', water w_f, water u_f, gauge pressure [Pa], buoyancy volume [m^3])."""
    rho0 = p[RHO_W]
    eta, uf, wf, duf, dwf, pdyn = kinematics(_amplitude(t_s, p), p[WAVE_K], p[WAVE_OMEGA],
                                             p[DEPTH], rho0, p[G], xh, z, t_s)
    p_gauge = rho0 * p[G] * z + pdyn
    if p_gauge < 0.0:
        p_gauge = 0.0
    rho = rho0 * (1.0 + p[KAPPA_W] * p_gauge)
    m = p[MASS]
    v_n = m / rho0
    vol = v_n + p[TRIM] + u_m3 - p[KAPPA_H] * v_n * p_gauge
    f = submerged_fraction(p[RADIUS], z + eta)
    v_sub = f * vol
    m_eff = m + p[CA] * rho * v_sub
    rel_w = w - wf
    rel_u = uh - uf
    drag = 0.5 * rho * p[CD] * p[AREA] * f
    dw = ((1.0 + p[CA]) * rho * v_sub * dwf + (m - rho * v_sub) * p[G]
          - drag * abs(rel_w) * rel_w) / m_eff
    du = ((1.0 + p[CA]) * rho * v_sub * duf - drag * abs(rel_u) * rel_u) / m_eff
    return dw, du, wf, uf, p_gauge, v_sub


@njit(cache=True)
def dynamics(t_s: float, x: np.ndarray, u_m3: float, p: np.ndarray) -> np.ndarray:
    """dx/dt for x = [z, w, x_h, u_h] and membrane volume u_m3 (python-control style)."""
    dw, du, _, _, _, _ = forces(t_s, x[0], x[1], x[2], x[3], u_m3, p)
    return np.array([x[1], dw, x[3], du])


@njit(cache=True, fastmath=True)
def gauge_pressure_pa(t_s: float, z: float, xh: float, p: np.ndarray) -> float:
    """Water pressure above atmospheric at the agent: rho g z + p_dyn (>= 0)."""
    _, _, _, _, _, pdyn = kinematics(_amplitude(t_s, p), p[WAVE_K], p[WAVE_OMEGA], p[DEPTH],
                                     p[RHO_W], p[G], xh, z, t_s)
    pg = p[RHO_W] * p[G] * z + pdyn
    return pg if pg > 0.0 else 0.0


@njit(cache=True, fastmath=True)
def rk4_step(t_s: float, x: np.ndarray, u_m3: float, p: np.ndarray, dt: float
             ) -> tuple[float, float, float]:
    """Advance x in place by dt (classical RK4 on :func:`forces`), then the tank bottom.

    Returns (w', w_f, u_f) at the start of the step, for the records."""
    z, w, xh, uh = x[0], x[1], x[2], x[3]
    h = 0.5 * dt
    a1, b1, wf, uf, _, _ = forces(t_s, z, w, xh, uh, u_m3, p)
    a2, b2, _, _, _, _ = forces(t_s + h, z + h * w, w + h * a1, xh + h * uh, uh + h * b1,
                                u_m3, p)
    w2 = w + h * a1
    u2 = uh + h * b1
    a3, b3, _, _, _, _ = forces(t_s + h, z + h * w2, w + h * a2, xh + h * u2, uh + h * b2,
                                u_m3, p)
    w3 = w + h * a2
    u3 = uh + h * b2
    a4, b4, _, _, _, _ = forces(t_s + dt, z + dt * w3, w + dt * a3, xh + dt * u3,
                                uh + dt * b3, u_m3, p)
    w4 = w + dt * a3
    u4 = uh + dt * b3
    x[0] = z + dt / 6.0 * (w + 2.0 * w2 + 2.0 * w3 + w4)
    x[1] = w + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    x[2] = xh + dt / 6.0 * (uh + 2.0 * u2 + 2.0 * u3 + u4)
    x[3] = uh + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
    bottom = p[DEPTH] - p[RADIUS]
    if x[0] > bottom:
        x[0] = bottom
        if x[1] > 0.0:
            x[1] = 0.0
    return a1, wf, uf


def terminal_velocity(cfg: PlantConfig, net_volume_m3: float) -> float:
    """Steady sink rate [m/s, down positive] for a body ``net_volume_m3`` light (< 0: heavy)."""
    f = -cfg.rho_water * cfg.g_m_s2 * net_volume_m3
    c = 0.5 * cfg.rho_water * cfg.drag_coef * cfg.frontal_area_m2
    return math.copysign(math.sqrt(abs(f) / c), f)
