"""Replay the control law over logged 40 Hz depth (the analysis' view of the firmware).

The same kernel as the simulated firmware (:func:`ada_ground.control.loop.control_loop`)
runs over the depth samples, with the stepper counter emulated from the homing
position, so d_hat, sigma and the command come out exactly as the agent computed them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from numba import njit

from ada_ground.control import gains
from ada_ground.control.hardware import DT_S, HOME_COUNT
from ada_ground.control.law import CS_SIZE, OUT_SIZE
from ada_ground.control.loop import control_loop
from ada_ground.control.personality import personality_code
from ada_ground.control.stepping import apply_steps
from ada_ground.errors import UsageError
from firmware_protocol import builds

COLUMNS = ("t_s", "z_m", "zdot_m_s", "zddot_m_s2", "z_d_m", "sigma_m_s2", "d_hat_n_s",
           "alpha_cmd_deg")


@njit(cache=True)
def replay_kernel(pers: int, k0: int, z_m: np.ndarray, p64: np.ndarray,
                  p32: np.ndarray) -> np.ndarray:
    """(len(z), OUT_SIZE) outputs of the law over ``z_m``, first loop index ``k0``."""
    n = z_m.shape[0]
    res = np.zeros((n, OUT_SIZE))
    cs64 = np.zeros(CS_SIZE)
    cs32 = np.zeros(CS_SIZE, dtype=np.float32)
    psi64 = np.zeros(15)
    psi32 = np.zeros(15, dtype=np.float32)
    out = np.zeros(OUT_SIZE)
    count = HOME_COUNT
    for k in range(n):
        steps = control_loop(pers, cs64, cs32, p64, p32, z_m[k], k0 + k, count, psi64,
                             psi32, out)
        count = apply_steps(count, steps)
        res[k, :] = out
    return res


def replay(t_s: np.ndarray, z_m: np.ndarray, params: Mapping[str, float] | None,
           personality: str = builds.PAPER) -> pd.DataFrame:
    """Run the law over a dive's 40 Hz depth ``z_m`` [m] sampled at ``t_s`` [s since start].

    Returns a DataFrame with columns t_s, z_m, zdot_m_s, zddot_m_s2, z_d_m, sigma_m_s2,
    d_hat_n_s (paper convention, N/s), alpha_cmd_deg. The state starts as at the dive
    start (observers and D zero, motor at the homing position).
    """
    t = np.asarray(t_s, dtype=np.float64)
    z = np.asarray(z_m, dtype=np.float64)
    if t.shape != z.shape or t.ndim != 1:
        raise UsageError(f"replay: t_s and z_m must be 1-D of equal length, got {t.shape}"
                         f" and {z.shape}")
    if t.size > 1 and not np.allclose(np.diff(t), DT_S, atol=1e-3):
        raise UsageError("replay: t_s is not sampled at the 40 Hz loop (25 ms steps)")
    pers = personality_code(personality)
    p64 = gains.pack(params)
    k0 = int(round(t[0] / DT_S)) if t.size else 0
    res = replay_kernel(pers, k0, z, p64, p64.astype(np.float32))
    return pd.DataFrame({
        "t_s": t, "z_m": z, "zdot_m_s": res[:, 0], "zddot_m_s2": res[:, 1],
        "z_d_m": res[:, 2], "sigma_m_s2": res[:, 3], "d_hat_n_s": res[:, 4],
        "alpha_cmd_deg": res[:, 5],
    })
