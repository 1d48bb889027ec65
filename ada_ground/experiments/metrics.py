"""The report's metrics of simulated dives, straight from the batch records.

Each figure is :mod:`analysis`'s definition applied to the record columns
(``ada_ground.sim.firmware.R_*``): the error is e = z − z_d with z the firmware's own
depth from pressure (what a log holds); ``rms_track_true_m`` is the same against the
true depth. Settling, the steady-state window and the post-descent RMS window are
:mod:`analysis.metrics`'; energy is eq. 22 as :mod:`analysis.energy` computes it from the
40 Hz gear angle; the wave orbit is :mod:`analysis.waves`' fit to the true motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ada_ground.control.hardware import DT_S
from ada_ground.sim import firmware as fw
from analysis.energy import motor_energy
from analysis.metrics import rms_after, tracking
from analysis.waves import wave_motion


@dataclass(frozen=True, slots=True)
class DiveMetrics:
    """One trial's figures (SI; energy in rad²/s of the motor angle, eq. 22)."""

    settling_s: float
    ss_mean_m: float
    ss_rms_m: float
    rms_track_m: float
    rms_track_true_m: float
    energy_rad2_s: float
    orbit_vertical_m: float
    orbit_horizontal_m: float


def dive_metrics(rec: np.ndarray, waves: bool = False) -> DiveMetrics:
    """Figures of one trial's records ``rec`` (n_loops, REC_SIZE); ``waves`` adds the
    orbit of the true motion."""
    t = np.arange(len(rec)) * DT_S
    zd = rec[:, fw.R_ZD]
    m = tracking(t, rec[:, fw.R_ZM], zd, step_like=False)
    e_true = rms_after(t, rec[:, fw.R_Z] - zd)
    energy = motor_energy(t, rec[:, fw.R_GAMMA]).e_motor_rad2_s
    ov = oh = math.nan
    if waves:
        truth = pd.DataFrame({"t_s": t, "z_m": rec[:, fw.R_Z], "x_m": rec[:, fw.R_X]})
        motion = wave_motion(t, rec[:, fw.R_ZM], truth)
        if motion is not None:
            ov, oh = motion.vertical_amplitude_m, motion.horizontal_amplitude_m
    return DiveMetrics(m.settling_time_s, m.steady_state_error_m, m.steady_state_rms_m,
                       m.rms_after_descent_m, e_true, energy, ov, oh)


def batch_metrics(records: np.ndarray, waves: bool = False) -> list[DiveMetrics]:
    """:func:`dive_metrics` for every trial of a batch."""
    return [dive_metrics(r, waves) for r in records]
