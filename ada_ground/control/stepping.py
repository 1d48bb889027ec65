"""How many motor steps the firmware issues in one 25 ms loop, and the step budget.

ada-affl-2017: ``n = 6 floor(|alpha - gamma| 256 / 18)``; the stepping loop runs
``i <= n`` so it makes n + 1 steps (at least one whenever alpha != gamma) while time
is left in the period (the budget). A command at or below -57.5 deg drives to the end
switch. paper: the nearest whole number of steps to the target, no extra step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ada_ground.control.hardware import ALPHA_MAX_DEG, STEP_DEG


@njit(cache=True, inline="always")
def step_budget(k_loop: int, rate_steps_s: float, dt_s: float) -> int:
    """Steps that fit into loop ``k_loop`` at ``rate_steps_s`` (62 or 63 at 2500/s)."""
    return int(math.floor((k_loop + 1) * rate_steps_s * dt_s)
               - math.floor(k_loop * rate_steps_s * dt_s))


@njit(cache=True, inline="always")
def gamma_of_count(count: int) -> float:
    """Gear angle [deg] of the firmware's step counter."""
    return count * STEP_DEG - ALPHA_MAX_DEG


@njit(cache=True, inline="always")
def steps_2017(alpha_deg, gamma_deg, count: int, budget: int) -> int:  # noqa: ANN001
    """Signed steps the published sketch makes this loop (float32 alpha, gamma)."""
    if alpha_deg <= np.float32(-ALPHA_MAX_DEG):
        return -min(count, budget)  # drive to the end switch
    if alpha_deg == gamma_deg:
        return 0
    n = 6 * int(math.floor(abs(alpha_deg - gamma_deg) * np.float32(256.0) / np.float32(18.0)))
    k = min(n + 1, budget)
    return k if alpha_deg > gamma_deg else -k


@njit(cache=True, inline="always")
def steps_paper(alpha_deg: float, gamma_deg: float, count: int, budget: int) -> int:
    """Signed steps towards the target, rounded, at most ``budget``."""
    if alpha_deg <= -ALPHA_MAX_DEG:
        return -min(count, budget)
    n = int(round(abs(alpha_deg - gamma_deg) / STEP_DEG))
    k = min(n, budget)
    return k if alpha_deg > gamma_deg else -k


@njit(cache=True, inline="always")
def apply_steps(count: int, steps: int) -> int:
    """The firmware's counter after ``steps``; the end switch holds it at 0."""
    count += steps
    return count if count > 0 else 0
