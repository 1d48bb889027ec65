"""Measured against fitted-simulated dives (``analyse report --sim``): the residual.

For each measured trial and the fitted simulator's dive from the same start and plan:
the RMS and largest difference of the firmware depth on the common time grid (t since
the dive start), the RMS difference of the gear angle, and the differences of the
report's own metrics (steady-state error, settling, RMS error) and the energy ratio at
the common rate. A single simulated dive has its own sensor-noise realisation, so the
depth residual has the noise in it; the metric differences are the comparison that
carries over.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from analysis.pipeline import TrialResult


@dataclass(frozen=True)
class FitResidual:
    """One measured dive against its fitted-simulated twin."""

    trial: str
    simulated: str
    rms_depth_m: float
    max_depth_m: float
    rms_gamma_deg: float
    ss_error_diff_m: float  # simulated − measured
    settling_diff_s: float
    rms_error_diff_m: float
    energy_ratio: float  # simulated / measured, common rate


def residual(measured: TrialResult, simulated: TrialResult) -> FitResidual:
    """The residual of one pair (module doc)."""
    tm, zm = measured.error.t_s, measured.error.z_m
    ts, zs = simulated.error.t_s, simulated.error.z_m
    grid = tm[(tm >= max(tm[0], ts[0])) & (tm <= min(tm[-1], ts[-1]))]
    dz = np.interp(grid, ts, zs) - np.interp(grid, tm, zm)
    tgm, gm = measured.trial.gamma()
    tgs, gs = simulated.trial.gamma()
    dg = np.interp(grid, tgs, gs) - np.interp(grid, tgm, gm)
    a, b = measured.metrics, simulated.metrics
    e_m, e_s = measured.energy.e_motor_rad2_s, simulated.energy.e_motor_rad2_s
    return FitResidual(measured.trial.name, simulated.trial.name,
                       float(np.sqrt(np.mean(dz**2))), float(np.max(np.abs(dz))),
                       float(np.sqrt(np.mean(dg**2))),
                       b.steady_state_error_m - a.steady_state_error_m,
                       b.settling_time_s - a.settling_time_s,
                       b.rms_after_descent_m - a.rms_after_descent_m,
                       e_s / e_m if e_m > 0 else float("nan"))


def pair(results: Sequence[TrialResult], suffix: str = "-sim") -> tuple[FitResidual, ...]:
    """Residuals of every result whose ``{name}{suffix}`` twin is among ``results``."""
    by_name = {r.trial.name: r for r in results}
    return tuple(residual(r, by_name[r.trial.name + suffix]) for r in results
                 if r.trial.name + suffix in by_name)
