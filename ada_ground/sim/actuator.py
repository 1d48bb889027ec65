"""The stepper, gear and membrane as hardware: end stops, the end switch, the volume.

The firmware decides how many steps to make (``ada_ground.control.stepping``, which also
holds the rate budget ACT_STEP_RATE); this module is what the steps do to the rack:
the physical position moves with the counter, stops at the mechanical upper end
(MAX_COUNT, steps there are lost) and at the end switch (count 0, where the firmware
re-zeroes its counter). Volume = A h_max gamma / alpha_max (firmware-facts.md), so the
quantisation is one step: 0.01171875 deg = 1.0 mm^3.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ada_ground.control.hardware import (
    ALPHA_MAX_DEG,
    HOME_COUNT,
    MAX_COUNT,
    STEP_DEG,
    SURFACE_COUNT,
    V_STROKE_M3,
)

# actuator state (int64 array): firmware counter, physical position, homing phase
COUNT = 0
POS = 1
HOMING = 2  # 0: driving to the end switch, 1: stepping forward to HOME_COUNT, 2: homed
ACT_SIZE = 3


def new_actuator(count: int = HOME_COUNT) -> np.ndarray:
    """Actuator state at ``count`` (default: homed), counter and rack agreeing."""
    return np.array([count, count, 2], dtype=np.int64)


@njit(cache=True)
def volume_of_pos(pos: int) -> float:
    """Membrane volume [m^3] at physical position ``pos`` (steps above the end switch)."""
    return V_STROKE_M3 * (pos * STEP_DEG - ALPHA_MAX_DEG) / ALPHA_MAX_DEG


@njit(cache=True)
def move(act: np.ndarray, steps: int) -> None:
    """Make ``steps`` (signed) motor steps: counter and rack, with end stops."""
    count = act[COUNT] + steps
    pos = act[POS] + steps
    if pos > MAX_COUNT:
        pos = MAX_COUNT  # the rack is at its stop, the counter goes on
    if pos <= 0:
        pos = 0
        count = 0  # the end switch closes: the firmware zeroes its counter
    if count < 0:
        count = 0
    act[COUNT] = count
    act[POS] = pos


@njit(cache=True)
def homing_steps(act: np.ndarray, budget: int) -> int:
    """Steps of the power-up homing: to the end switch, then HOME_COUNT forward."""
    if act[HOMING] == 0:
        if act[POS] == 0:
            act[HOMING] = 1
        else:
            return -min(act[POS], budget)
    if act[HOMING] == 1:
        left = HOME_COUNT - act[COUNT]
        if left <= 0:
            act[HOMING] = 2
            return 0
        return min(left, budget)
    return 0


@njit(cache=True)
def surfacing_steps(act: np.ndarray, budget: int) -> int:
    """Steps towards SURFACE_COUNT (gamma ~ +47.97 deg) when the log is full."""
    left = SURFACE_COUNT - act[COUNT]
    if left > 0:
        return min(left, budget)
    if left < 0:
        return -min(-left, budget)
    return 0
