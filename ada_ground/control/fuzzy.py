"""Fuzzy memberships Psi(sigma) of eq. 6, in the paper's and the published sketch's shape.

paper: n triangular sets with centres evenly spaced over [-2 Phi, 2 Phi], neighbours
crossing at 1/2; the two outer sets are shoulders that stay 1 beyond +-2 Phi. They
form a partition of unity, and are normalised again (psi_i = w_i / sum w, eq. 6).

ada-affl-2017: 7 sets over the centres Dc = Phi [-2, -1, -1/4, -1/20, -1/40, 0, 1/40,
1/20, 1/4, 1, 2] exactly as shared/firmware-facts.md describes them, NOT normalised:
they sum to 1 on [-Phi, Phi], less on the outer ramps, and are all 0 outside +-2 Phi.
"""

from __future__ import annotations

import numpy as np
from numba import njit

N_2017 = 7
DC_2017 = np.array([-2.0, -1.0, -0.25, -0.05, -0.025, 0.0, 0.025, 0.05, 0.25, 1.0, 2.0],
                   dtype=np.float32)


@njit(cache=True, inline="always")
def memberships_paper(sigma: float, width: float, n: int, psi: np.ndarray) -> None:
    """Fill psi[:n] (float64) for sigma [m/s^2]; ``width`` is Phi (CTRL_FUZZ_W).

    At most two neighbouring sets fire: w_i = 1 - |sigma - c_i| / step, shoulders outside.
    """
    step = 4.0 * width / (n - 1)
    for i in range(n):
        psi[i] = 0.0
    pos = (sigma + 2.0 * width) / step  # 0 at the first centre, n - 1 at the last
    if pos <= 0.0:
        psi[0] = 1.0
        return
    if pos >= n - 1:
        psi[n - 1] = 1.0
        return
    i = int(pos)
    frac = pos - i
    w_lo = 1.0 - frac
    total = w_lo + frac
    psi[i] = w_lo / total
    if i + 1 < n:
        psi[i + 1] = frac / total


@njit(cache=True, inline="always")
def memberships_2017(s, width, psi: np.ndarray) -> None:  # noqa: ANN001
    """Fill psi[:7] (float32) with the sketch's un-normalised sets; s, width float32."""
    one = np.float32(1.0)
    zero = np.float32(0.0)
    dc = np.empty(11, dtype=np.float32)
    for i in range(11):
        dc[i] = width * DC_2017[i]
    # Psi0: rises dc0 -> dc1, 1 up to dc2, falls to 0 at dc3
    if dc[0] < s < dc[1]:
        psi[0] = (s - dc[0]) / (dc[1] - dc[0])
    elif dc[1] <= s <= dc[2]:
        psi[0] = one
    elif dc[2] < s < dc[3]:
        psi[0] = (dc[3] - s) / (dc[3] - dc[2])
    else:
        psi[0] = zero
    # Psi1..Psi5: triangles, feet dc[n+1], dc[n+3], peak dc[n+2]
    for n in range(1, 6):
        a = dc[n + 1]
        b = dc[n + 2]
        c = dc[n + 3]
        if a < s <= b:
            psi[n] = (s - a) / (b - a)
        elif b < s < c:
            psi[n] = (c - s) / (c - b)
        else:
            psi[n] = zero
    # Psi6: rises dc7 -> dc8, 1 up to dc9, falls to 0 at dc10
    if dc[7] < s < dc[8]:
        psi[6] = (s - dc[7]) / (dc[8] - dc[7])
    elif dc[8] <= s <= dc[9]:
        psi[6] = one
    elif dc[9] < s < dc[10]:
        psi[6] = (dc[10] - s) / (dc[10] - dc[9])
    else:
        psi[6] = zero
