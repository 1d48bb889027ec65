"""One 40 Hz firmware control loop on a depth sample: profile, law, stepping rule.

This is what both the simulated firmware and :mod:`ada_ground.control.replay` run, so
a replay over the logged depth reproduces the simulator's d_hat and command exactly.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ada_ground.control import gains
from ada_ground.control.hardware import DT_S
from ada_ground.control.law import law_2017, law_paper
from ada_ground.control.personality import AFFL_2017
from ada_ground.control.profiles import desired
from ada_ground.control.stepping import (
    gamma_of_count,
    step_budget,
    steps_2017,
    steps_paper,
)


@njit(cache=True)
def control_loop(pers: int, cs64: np.ndarray, cs32: np.ndarray, p64: np.ndarray,
                 p32: np.ndarray, z_m: float, k_loop: int, count: int, psi64: np.ndarray,
                 psi32: np.ndarray, out: np.ndarray) -> int:
    """Run loop ``k_loop`` of a dive on depth ``z_m`` with the motor at ``count``.

    Returns the signed number of motor steps the firmware makes in this loop; fills
    ``out`` (see law.O_*). For ada-affl-2017 z_m is rounded to float32 first, as the
    sketch holds it; the paper personality uses it as given.
    """
    t_s = k_loop * DT_S
    zd, zd1, zd2, zd3 = desired(int(p64[gains.PROF_KIND]), t_s, p64[gains.PROF_DEPTH],
                                p64[gains.PROF_AMPL], p64[gains.PROF_PERIOD])
    budget = step_budget(k_loop, p64[gains.STEP_RATE], DT_S)
    gamma = gamma_of_count(count)
    if pers == AFFL_2017:
        f = np.float32
        g32 = f(gamma)
        alpha = law_2017(cs32, p32, f(z_m), f(zd), f(zd1), f(zd2), f(zd3), g32, psi32, out)
        return steps_2017(alpha, g32, count, budget)
    law_paper(cs64, p64, z_m, zd, zd1, zd2, zd3, gamma, DT_S, psi64, out)
    return steps_paper(out[5], gamma, count, budget)
