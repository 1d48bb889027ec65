"""Desired depth profiles z_d(t) with their first three derivatives (eq. 4 needs z_d''')."""

from __future__ import annotations

import math

from numba import njit

HOLD = 0
SINE = 1
STEPS = 2
ISOBAR = 3


@njit(cache=True, inline="always")
def desired(kind: int, t_s: float, depth_m: float, ampl_m: float,
            period_s: float) -> tuple[float, float, float, float]:
    """(z_d, z_d', z_d'', z_d''') at ``t_s`` since the dive start (firmware_protocol.Profile).

    hold / isobar: constant ``depth_m`` (under waves the pressure-derived depth is an
    isobar); sine: ``depth + ampl sin(2 pi t / period)``; steps: ``depth`` for the first
    half period, ``depth + ampl`` for the second (derivatives 0 between the jumps).
    """
    if kind == SINE:
        w = 2.0 * math.pi / period_s
        s = math.sin(w * t_s)
        c = math.cos(w * t_s)
        return (depth_m + ampl_m * s, ampl_m * w * c, -ampl_m * w * w * s,
                -ampl_m * w * w * w * c)
    if kind == STEPS:
        phase = (t_s % period_s) / period_s
        return (depth_m + (ampl_m if phase >= 0.5 else 0.0), 0.0, 0.0, 0.0)
    return (depth_m, 0.0, 0.0, 0.0)
