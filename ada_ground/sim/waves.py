"""Linear (Airy) surface waves: dispersion, particle kinematics, dynamic pressure.

Formulas (physics-notes.md; Newman, Marine Hydrodynamics, ch. 6) with z_up measured
up from the still surface, theta = k x - omega t, amplitude a = H / 2, depth h:

    omega^2 = g k tanh(k h)                                  dispersion
    eta     = a cos(theta)                                   surface elevation
    u       =  a omega cosh k(h+z_up) / sinh kh  cos(theta)  horizontal velocity
    w_up    =  a omega sinh k(h+z_up) / sinh kh  sin(theta)  vertical velocity
    p_dyn   =  rho g a cosh k(h+z_up) / cosh kh  cos(theta)  dynamic pressure

The accelerations are the material ones, Du/Dt = du/dt + u du/dx + w du/dz, evaluated at
the agent (the Morison equation's fluid acceleration): a neutrally buoyant body then
moves exactly as a parcel of this velocity field, Stokes drift included. The kernels
return everything in the simulator's frame (z down): w_down = -w_up. Above the still
surface the fields are held at their z_up = 0 values.
"""

from __future__ import annotations

import math

from numba import njit


def wave_number(period_s: float, depth_m: float, g: float = 9.81) -> float:
    """k [rad/m] solving omega^2 = g k tanh(k h) (Newton from the deep-water guess)."""
    omega = 2.0 * math.pi / period_s
    k = omega * omega / g
    for _ in range(50):
        t = math.tanh(k * depth_m)
        f = g * k * t - omega * omega
        df = g * t + g * k * depth_m * (1.0 - t * t)
        step = f / df
        k -= step
        if abs(step) < 1e-14 * k:
            break
    return k


def orbit_semi_axes(height_m: float, period_s: float, depth_m: float,
                    z_m: float) -> tuple[float, float]:
    """(horizontal, vertical) particle-orbit semi-axes [m] at depth ``z_m`` (down)."""
    a = height_m / 2.0
    k = wave_number(period_s, depth_m)
    s = math.sinh(k * depth_m)
    return (a * math.cosh(k * (depth_m - z_m)) / s, a * math.sinh(k * (depth_m - z_m)) / s)


def isobar_amplitude(height_m: float, period_s: float, depth_m: float, z_m: float) -> float:
    """Vertical excursion [m] of the isobar through depth ``z_m`` at a fixed x."""
    a = height_m / 2.0
    k = wave_number(period_s, depth_m)
    return a * math.cosh(k * (depth_m - z_m)) / math.cosh(k * depth_m)


RAMP_PERIODS = 3.0  # a wave train arriving: amplitude ramps up over three periods


@njit(cache=True, fastmath=True)
def ramp(t_s: float, t0_s: float, period_s: float) -> float:
    """0 before t0, then sin^2 up to 1 over RAMP_PERIODS periods (the train's front);
    t0 <= 0: waves everywhere from the start, no ramp."""
    if t0_s <= 0.0:
        return 1.0
    if t_s <= t0_s:
        return 0.0
    r = (t_s - t0_s) / (RAMP_PERIODS * period_s)
    if r >= 1.0:
        return 1.0
    s = math.sin(0.5 * math.pi * r)
    return s * s


@njit(cache=True, fastmath=True)
def kinematics(a: float, k: float, omega: float, h: float, rho: float, g: float,
               x_m: float, z_m: float, t_s: float
               ) -> tuple[float, float, float, float, float, float]:
    """(eta, u, w_down, Du/Dt, Dw_down/Dt, p_dyn) at (x, z down) and t; all 0 if a = 0."""
    if a == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    z_up = -z_m
    if z_up > 0.0:
        z_up = 0.0
    if z_up < -h:
        z_up = -h
    th = k * x_m - omega * t_s
    c = math.cos(th)
    s = math.sin(th)
    ch = math.cosh(k * (h + z_up))
    sh = math.sinh(k * (h + z_up))
    skh = math.sinh(k * h)
    hor = ch / skh
    ver = sh / skh
    u = a * omega * hor * c
    w_up = a * omega * ver * s
    awk = a * omega * k
    du = a * omega * omega * hor * s + u * (-awk * hor * s) + w_up * (awk * ver * c)
    dw_up = -a * omega * omega * ver * c + u * (awk * ver * c) + w_up * (awk * hor * s)
    p_dyn = rho * g * a * ch / math.cosh(k * h) * c
    return a * c, u, -w_up, du, -dw_up, p_dyn
