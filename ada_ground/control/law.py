"""THE control law: sigma (eq. 7), d_hat = D^T Psi (eq. 6), adaptation (eqs. 11, 13), FL (eq. 4).

Two arithmetic flavours over one state layout (``cs``, float64 or float32):

* :func:`law_paper` — eq. 4 as printed, float64, normalised memberships, projection.
  The command is the membrane volume u converted to a gear angle in degrees.
* :func:`law_2017` — the published sketch (shared/firmware-facts.md), float32: its
  observer update order (z' 25 % and z'' 44 % low, see observer.py), un-normalised
  memberships, ``D <- D - dt phi_s s Psi`` without projection, internal
  d_hat = -d_hat_paper / m, and the commanded-angle units quirk (a fraction of the
  stroke used as degrees). phi_s = CTRL_PHI / MODEL_MASS so that CTRL_PHI means the
  same adaptation rate (paper convention) in both personalities.

Both write sigma [m/s^2], d_hat in the paper's N/s and the command [deg] to ``out``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ada_ground.control import gains
from ada_ground.control.adaptive import adapt_projected
from ada_ground.control.fuzzy import N_2017, memberships_2017, memberships_paper
from ada_ground.control.hardware import ALPHA_MAX_DEG, G_M_S2, V_STROKE_M3
from ada_ground.control.observer import smo_stage, smo_stage_2017

# controller state layout (cs)
X1 = 0  # observer on z: x1 ~ z
X2 = 1  # observer on z: x2 ~ z'
Y1 = 2  # observer on z': y1 ~ z'
Y2 = 3  # observer on z': y2 ~ z''
D0 = 4  # D_1 .. D_n (n <= 15); paper: N/s, 2017: the sketch's m/s^3
CS_SIZE = D0 + 15

# outputs of one loop (out, float64)
O_ZDOT = 0
O_ZDDOT = 1
O_ZD = 2
O_SIGMA = 3
O_DHAT = 4  # paper convention, N/s
O_ALPHA = 5  # commanded gear angle, deg
OUT_SIZE = 6


@njit(cache=True, inline="always")
def law_paper(cs: np.ndarray, p: np.ndarray, z_m: float, zd: float, zd1: float, zd2: float,
              zd3: float, gamma_deg: float, dt: float, psi: np.ndarray,
              out: np.ndarray) -> None:
    """One loop of eqs. 4, 6, 7, 11, 13 on measured depth z_m; fills ``out``."""
    x1, x2 = smo_stage(cs[X1], cs[X2], z_m, p[gains.OBS_RHO], p[gains.OBS_TAU], dt, 1.0)
    y1, y2 = smo_stage(cs[Y1], cs[Y2], x2, p[gains.OBS_RHO], p[gains.OBS_TAU], dt, 1.0)
    cs[X1] = x1
    cs[X2] = x2
    cs[Y1] = y1
    cs[Y2] = y2
    lam = p[gains.LAMBDA]
    e0 = z_m - zd
    e1 = x2 - zd1
    e2 = y2 - zd2
    sigma = e2 + 2.0 * lam * e1 + lam * lam * e0  # eq. 7
    d_hat = 0.0
    if p[gains.KIND] == 1.0:
        n = int(p[gains.FUZZ_N])
        memberships_paper(sigma, p[gains.FUZZ_W], n, psi)
        for i in range(n):
            d_hat += cs[D0 + i] * psi[i]  # eq. 6
        adapt_projected(cs, psi, n, p[gains.PHI], sigma, p[gains.DELTA], dt, D0)
    m = p[gains.MASS]
    arg = p[gains.ALPHA] * p[gains.RHO] * G_M_S2
    v = V_STROKE_M3 * gamma_deg / ALPHA_MAX_DEG
    u = v + (-m * (zd3 - 3.0 * lam * e2 - 3.0 * lam * lam * e1 - lam * lam * lam * e0)
             + d_hat) / arg  # eq. 4
    alpha = u / V_STROKE_M3 * ALPHA_MAX_DEG
    out[O_ZDOT] = x2
    out[O_ZDDOT] = y2
    out[O_ZD] = zd
    out[O_SIGMA] = sigma
    out[O_DHAT] = d_hat
    out[O_ALPHA] = min(max(alpha, -ALPHA_MAX_DEG), ALPHA_MAX_DEG)


@njit(cache=True, inline="always")
def law_2017(cs: np.ndarray, p: np.ndarray, z_m, zd, zd1, zd2, zd3, gamma_deg,  # noqa: ANN001
             psi: np.ndarray, out: np.ndarray):  # noqa: ANN201
    """One loop of the published sketch in float32 (cs, p, psi float32); returns alpha (f32)."""
    f = np.float32
    dt = f(0.025)
    x1, x2 = smo_stage_2017(cs[X1], cs[X2], z_m, p[gains.OBS_RHO], p[gains.OBS_TAU], dt, f(1.0))
    y1, y2 = smo_stage_2017(cs[Y1], cs[Y2], x2, p[gains.OBS_RHO], p[gains.OBS_TAU], dt, f(1.0))
    cs[X1] = x1
    cs[X2] = x2
    cs[Y1] = y1
    cs[Y2] = y2
    lam = p[gains.LAMBDA]
    e = z_m - zd
    ed = x2 - zd1
    edd = y2 - zd2
    s = edd + f(2.0) * lam * ed + lam * lam * e
    d_hat = f(0.0)
    m = p[gains.MASS]
    if p[gains.KIND] == f(1.0):
        memberships_2017(s, p[gains.FUZZ_W], psi)
        phi_s = p[gains.PHI] / m
        for i in range(N_2017):
            d_hat += psi[i] * cs[D0 + i]
        for i in range(N_2017):
            cs[D0 + i] = cs[D0 + i] - dt * phi_s * s * psi[i]
    stroke = f(4.91e-4) * f(0.01)
    amax = f(ALPHA_MAX_DEG)
    v_act = stroke * gamma_deg / amax
    v_w = v_act - (m / (p[gains.ALPHA] * p[gains.RHO] * f(G_M_S2))) * (
        zd3 - f(3.0) * lam * edd - f(3.0) * lam * lam * ed - lam * lam * lam * e + d_hat)
    alpha = v_w / stroke  # a fraction of the stroke, then used as degrees (the quirk)
    alpha = min(max(alpha, -amax), amax)
    out[O_ZDOT] = x2
    out[O_ZDDOT] = y2
    out[O_ZD] = zd
    out[O_SIGMA] = s
    out[O_DHAT] = -float(m) * float(d_hat)
    out[O_ALPHA] = alpha
    return alpha
