"""The report's metrics of simulated dives, straight from the batch records.

Each figure is :mod:`analysis`'s definition applied to the record columns
(``ada_ground.sim.firmware.R_*``): the error is e = z − z_d with z the firmware's own
depth from pressure (what a log holds); ``rms_track_true_m`` is the same against the
true depth. Settling, the steady-state window and the post-descent RMS window are
:mod:`analysis.metrics`'; energy is eq. 22 as :mod:`analysis.energy` computes it (at the
common 2 Hz, and every loop); the share of loops at the rate limit is
:func:`analysis.energy.rate_limited_share`; the d̂ spectra are :mod:`analysis.welch`'s
over the firmware's own 40 Hz d̂ (what the report's replay reproduces); the wave orbit
is :mod:`analysis.waves`' fit to the true motion.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ada_ground.control.hardware import DT_S
from ada_ground.sim import firmware as fw
from analysis.energy import motor_energy, rate_limited_share
from analysis.metrics import rms_after, tracking
from analysis.pipeline import DOMINANT_BAND_HZ
from analysis.waves import wave_motion
from analysis.welch import WelchSpectrum, average, welch_spectrum


@dataclass(frozen=True, slots=True)
class DiveMetrics:
    """One trial's figures (SI; energy in rad²/s of the motor angle, eq. 22)."""

    settling_s: float
    ss_mean_m: float
    ss_rms_m: float
    rms_track_m: float
    rms_track_true_m: float
    energy_rad2_s: float  # at the common 2 Hz
    orbit_vertical_m: float
    orbit_horizontal_m: float
    energy_loop_rad2_s: float = math.nan  # every 25 ms loop
    rate_limit_share: float = math.nan
    dhat_dominant_hz: float = math.nan
    overshoot_m: float = math.nan  # past z_d in the initial step's direction (constant z_d)


def dhat_welch(rec: np.ndarray, decimation: int = 1) -> WelchSpectrum | None:
    """Welch spectrum of the firmware's 40 Hz d̂, or of every ``decimation``-th loop's
    (20: the 2 Hz EEPROM samples, aliased); None when d̂ ≡ 0."""
    d = rec[::decimation, fw.R_DHAT]
    if not np.any(d != 0):
        return None
    return welch_spectrum(d, 1.0 / (DT_S * decimation), "d_hat", "N/s")


def dive_metrics(rec: np.ndarray, waves: bool = False, step_rate: float = 2500.0
                 ) -> DiveMetrics:
    """Figures of one trial's records ``rec`` (n_loops, REC_SIZE); ``waves`` adds the
    orbit of the true motion."""
    t = np.arange(len(rec)) * DT_S
    zd = rec[:, fw.R_ZD]
    m = tracking(t, rec[:, fw.R_ZM], zd, step_like=bool(np.ptp(zd) == 0))
    # the true depth below the point where the firmware took p0 (the surface, or where
    # the agent was held for the published start)
    e_true = rms_after(t, rec[:, fw.R_Z] - rec[0, fw.R_Z] - zd)
    energy = motor_energy(t, rec[:, fw.R_GAMMA])
    ov = oh = math.nan
    if waves:
        truth = pd.DataFrame({"t_s": t, "z_m": rec[:, fw.R_Z], "x_m": rec[:, fw.R_X]})
        motion = wave_motion(t, rec[:, fw.R_ZM], truth)
        if motion is not None:
            ov, oh = motion.vertical_amplitude_m, motion.horizontal_amplitude_m
    w = dhat_welch(rec)
    return DiveMetrics(m.settling_time_s, m.steady_state_error_m, m.steady_state_rms_m,
                       m.rms_after_descent_m, e_true, energy.e_motor_rad2_s, ov, oh,
                       energy.e_loop_motor_rad2_s,
                       rate_limited_share(t, rec[:, fw.R_GAMMA], step_rate),
                       w.dominant_hz(*DOMINANT_BAND_HZ) if w is not None else math.nan,
                       m.overshoot_m)


def batch_metrics(records: np.ndarray, waves: bool = False, step_rate: float = 2500.0
                  ) -> list[DiveMetrics]:
    """:func:`dive_metrics` for every trial of a batch."""
    return [dive_metrics(r, waves, step_rate) for r in records]


def group_dhat_welch(records: Sequence[np.ndarray], decimation: int = 1
                     ) -> WelchSpectrum | None:
    """The trials' d̂ Welch spectra averaged (None when d̂ ≡ 0 in all)."""
    parts = [w for w in (dhat_welch(r, decimation) for r in records) if w is not None]
    return average(parts) if parts else None
