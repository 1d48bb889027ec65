"""The adaptive law of eq. 11 with the projection of eq. 13 (paper personality, float64)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def adapt_projected(d: np.ndarray, psi: np.ndarray, n: int, phi: float, sigma: float,
                    delta: float, dt: float, off: int = 0) -> None:
    """One explicit-Euler step of D' = phi sigma Psi (eq. 11), projected (eq. 13).

    On the sphere |D| = delta an outward update is replaced by its tangential part
    (I - D D^T / D^T D) phi sigma Psi; after the step |D| is scaled back to delta if the
    finite step left the ball, so |D| <= delta holds at every sample. delta = 0: no bound.
    D is ``d[off:off + n]``.
    """
    norm2 = 0.0
    dot = 0.0
    for i in range(n):
        norm2 += d[off + i] * d[off + i]
        dot += d[off + i] * psi[i]
    g = phi * sigma
    project = delta > 0.0 and norm2 >= delta * delta and g * dot > 0.0
    coef = dot / norm2 if project else 0.0
    for i in range(n):
        d[off + i] += dt * g * (psi[i] - coef * d[off + i])
    if delta > 0.0:
        norm2 = 0.0
        for i in range(n):
            norm2 += d[off + i] * d[off + i]
        if norm2 > delta * delta:
            scale = delta / math.sqrt(norm2)
            for i in range(n):
                d[off + i] *= scale
