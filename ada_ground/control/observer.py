"""The sliding-mode observer the firmware uses for z' and z'' (paper ref. [25]).

One stage: ``x1 <- x1 - dt rho sat(x1 - x)``, then
``x2 <- x2 + (dt/tau)(-x2 - rho sat(x1 - x))`` with the updated x1; x2 is the
estimate of x'. Run on z it gives z'; run again on that z' it gives z''.
Written once and compiled for both float64 (paper) and float32 (ada-affl-2017):
every argument must have the same float type, ``one`` carries it for the boundary layer.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def smo_stage(x1, x2, x, rho, tau, dt, one):  # noqa: ANN001, ANN201 (typed by numba)
    """One observer update; returns (x1, x2). Boundary layer = ``one`` (1 in the sketch)."""
    err = x1 - x
    sat = min(max(err, -one), one)
    x1 = x1 - dt * rho * sat
    err = x1 - x
    sat = min(max(err, -one), one)
    x2 = x2 + (dt / tau) * (-x2 - rho * sat)
    return x1, x2
