"""Synthetic dives with known shape, for tests and benchmarks (not a simulator).

z(t) follows z_d with a decaying error, an offset ``offset_m`` (FL-like) and a 0.4 Hz
ripple; γ follows the ripple; d̂ (AFFL only) is a 0.4 Hz line plus the profile line.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis.inputs import Trial
from analysis.trajectory import desired
from firmware_protocol.params import Profile, complete


def dive(controller: str = "AFFL", profile: int = Profile.HOLD, duration_s: float = 64.0,
         offset_m: float | None = None, seed: int = 0, name: str | None = None) -> Trial:
    """One synthetic trial as :mod:`analysis.inputs` would load it."""
    rng = np.random.default_rng(seed)
    p = complete({"CTRL_KIND": 1 if controller == "AFFL" else 0, "PROF_KIND": profile,
                  "DIVE_DURATION": min(duration_s, 3600.0)})
    n = int(round(duration_s * 40))
    t = np.arange(n) / 40.0
    zd = desired(t, p).z_d_m
    off = (0.005 if controller == "AFFL" else 0.04) if offset_m is None else offset_m
    e = (-zd[0] - off) * np.exp(-t / 3.0) * np.cos(0.5 * t) + off
    z = zd + e + 0.003 * np.sin(2 * np.pi * 0.4 * t) + rng.normal(0, 1e-4, n)
    gamma = 10.0 * np.sin(2 * np.pi * 0.4 * t) * (1 - np.exp(-t / 5.0))
    gamma = np.round(gamma / 0.01171875) * 0.01171875
    samples = pd.DataFrame({"t_s": t, "z_m": z, "gamma_deg": gamma})
    rec = samples.iloc[::20].reset_index(drop=True)
    zdot = np.gradient(z, t)[::20]
    rec = rec.assign(zdot_m_s=zdot, alpha_cmd_deg=rec["gamma_deg"])
    if controller == "AFFL":
        d = 0.02 * np.sin(2 * np.pi * 0.4 * rec["t_s"]) + 0.01 * np.sin(
            2 * np.pi * rec["t_s"] / 30.0) * (profile == Profile.SINE)
        rec = rec.assign(d_hat_n_s=d)
    exp = {Profile.HOLD: "hold", Profile.SINE: "sine"}.get(profile, "waves")
    return Trial(name or f"{exp}-{controller.lower()}-{seed}", controller, exp, "synthetic",
                 "synthetic", "paper", p, rec, samples, None)
