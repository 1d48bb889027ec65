"""Figures of merit of simulated dives, for the sweep and the validation report.

All from the batch records (``ada_ground.sim.firmware.R_*``), per trial:

* settling time: the first time after which the measured depth stays within +-5 % of
  the profile's depth around its own final mean (the mean over the last 20 s), so that
  a steady-state offset does not count as "not settled";
* steady-state error: mean and RMS of e = z - z_d over the last 20 s;
* RMS tracking error: RMS of e for t >= 10 s (after the descent from the surface);
* motor energy (eq. 22): E = integral of (d gamma / dt)^2 dt, gamma in rad;
* wave orbit: amplitudes of the true vertical / horizontal motion at the encounter
  frequency (least-squares sinusoid over the last 40 s, at the frequency within
  0.9 .. 1.1 omega that fits best: the agent drifts with the Stokes drift, so it meets
  the crests slightly less often than a fixed point does; a fit at omega itself would
  smear the phase over 40 s and understate the orbit).

e is the firmware's measured error (z from pressure, as the paper's logs show it);
the true-depth error is reported next to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ada_ground.control.hardware import DT_S
from ada_ground.sim import firmware as F

LAST_S = 20.0
SKIP_S = 10.0


@dataclass(frozen=True, slots=True)
class DiveMetrics:
    """One trial's figures (SI; energy in rad^2/s)."""

    settling_s: float
    ss_mean_m: float
    ss_rms_m: float
    rms_track_m: float
    rms_track_true_m: float
    energy_rad2_s: float
    orbit_vertical_m: float
    orbit_horizontal_m: float


def settling_time(t_s: np.ndarray, z_m: np.ndarray, band_m: float, final_m: float) -> float:
    """First time after which |z - final| <= band for the rest of the record (nan if never)."""
    outside = np.flatnonzero(np.abs(z_m - final_m) > band_m)
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    return float(t_s[last + 1]) if last + 1 < len(t_s) else math.nan


def sinusoid_amplitude(t_s: np.ndarray, y: np.ndarray, omega: float) -> float:
    """Amplitude of the best fit a cos(wt) + b sin(wt) + c + d t to y."""
    a = np.column_stack([np.cos(omega * t_s), np.sin(omega * t_s), np.ones_like(t_s), t_s])
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    return float(math.hypot(coef[0], coef[1]))


def encounter_amplitude(t_s: np.ndarray, y: np.ndarray, omega: float) -> float:
    """Largest :func:`sinusoid_amplitude` over frequencies 0.9 .. 1.1 omega."""
    return max(sinusoid_amplitude(t_s, y, w) for w in np.linspace(0.9, 1.1, 81) * omega)


def dive_metrics(rec: np.ndarray, depth_m: float, wave_period_s: float | None = None
                 ) -> DiveMetrics:
    """Figures of one trial's records ``rec`` (n_loops, REC_SIZE)."""
    t = np.arange(len(rec)) * DT_S
    zm = rec[:, F.R_ZM]
    zd = rec[:, F.R_ZD]
    e = zm - zd
    e_true = rec[:, F.R_Z] - zd
    last = t >= t[-1] - LAST_S + 1e-9
    after = t >= SKIP_S
    final = float(np.mean(zm[last] - zd[last]))
    settle = settling_time(t, e, 0.05 * max(depth_m, 0.05), final)
    gamma = np.deg2rad(rec[:, F.R_GAMMA])
    rate = np.diff(gamma) / DT_S
    energy = float(np.sum(rate * rate) * DT_S)
    ov = oh = math.nan
    if wave_period_s:
        w = 2.0 * math.pi / wave_period_s
        tail = t >= t[-1] - 40.0
        ov = encounter_amplitude(t[tail], rec[tail, F.R_Z], w)
        oh = encounter_amplitude(t[tail], rec[tail, F.R_X], w)
    return DiveMetrics(settle, final, float(np.sqrt(np.mean(e[last] ** 2))),
                       float(np.sqrt(np.mean(e[after] ** 2))),
                       float(np.sqrt(np.mean(e_true[after] ** 2))), energy, ov, oh)


def batch_metrics(records: np.ndarray, depth_m: float, wave_period_s: float | None = None
                  ) -> list[DiveMetrics]:
    """:func:`dive_metrics` for every trial of a batch."""
    return [dive_metrics(r, depth_m, wave_period_s) for r in records]
