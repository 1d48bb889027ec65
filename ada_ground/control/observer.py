"""The sliding-mode observer for z' and z'' (paper ref. [25]), in two discretisations.

Continuous form: x1' = -rho sat(x1 - x), x2' = (-x2 - rho sat(x1 - x)) / tau, so x2
estimates x' (low-passed by tau). Run on z it gives z'; run again on that z' it gives z''.

* :func:`smo_stage` (paper): explicit Euler, both updates from the same x1. In steady
  tracking of a ramp x2 -> x' exactly.
* :func:`smo_stage_2017` (the published sketch, firmware-facts.md): x2 is updated with
  the *already updated* x1. In steady tracking x1 - x is then (1 - dt rho) times the
  lag, so x2 -> (1 - dt rho) x' = 0.75 x' at rho = 10, dt = 25 ms: the sketch's z' is 25 %
  low and its z'' (two stages) 44 % low; for dt rho > 2 it diverges.

Written once per discretisation and compiled for float64 (paper) and float32 (sketch):
every argument must have the same float type; ``one`` is the boundary layer (1 m).
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def smo_stage(x1, x2, x, rho, tau, dt, one):  # noqa: ANN001, ANN201 (typed by numba)
    """One explicit-Euler observer update; returns (x1, x2)."""
    err = x1 - x
    sat = min(max(err, -one), one)
    x1 = x1 - dt * rho * sat
    x2 = x2 + (dt / tau) * (-x2 - rho * sat)
    return x1, x2


@njit(cache=True, inline="always")
def smo_stage_2017(x1, x2, x, rho, tau, dt, one):  # noqa: ANN001, ANN201
    """The sketch's update order: x2 sees sat(x1_new - x); returns (x1, x2)."""
    err = x1 - x
    sat = min(max(err, -one), one)
    x1 = x1 - dt * rho * sat
    err = x1 - x
    sat = min(max(err, -one), one)
    x2 = x2 + (dt / tau) * (-x2 - rho * sat)
    return x1, x2
