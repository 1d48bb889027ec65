"""Trials in, results out: every computation of the report, with no I/O.

:func:`analyse_trial` runs the per-trial chain (tracking error → phase portrait →
eq. 8 bounds → metrics → energy → d̂ from its best source, its spectrum and the Welch
spectra of d̂, z̃ and γ → waves); :func:`analyse` adds the per-controller and
per-experiment summary (mean ± std and median with its 5–95 % band) and the groups'
averaged Welch spectra. Writers (metrics_json, html_writer, rerun_writer, terminal)
take the :class:`Report`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from analysis import dhat as dhat_mod
from analysis.campaign import Distribution, group_distributions, group_welch
from analysis.energy import ANGLE_UNIT, Energy, motor_energy, rate_limited_share
from analysis.errors import SignalError
from analysis.inputs import Trial
from analysis.metrics import MeanStd, Tracking, group_stats, mean_std, tracking
from analysis.phase import Eq8Bounds, PhasePortrait, compensated_share, eq8_bounds, from_tracking
from analysis.spectrum import Spectrum, amplitude_spectrum
from analysis.trajectory import (
    DEFAULT_DIFF,
    Differentiator,
    EstimateCheck,
    TrackingError,
    check_against,
    profile_period_s,
    sample_interval_s,
    tracking_error,
)
from analysis.waves import WaveMotion, wave_motion
from analysis.welch import WelchSpectrum, welch_spectrum
from firmware_protocol.params import Profile

SUMMARY_KEYS = ("rms_error_m", "steady_state_error_m", "steady_state_rms_m", "settling_time_s",
                "iae_m_s", "overshoot_m", "energy", "energy_gear_rad2_s", "energy_loop_rad2_s",
                "rate_limit_share", "bound_m_s3", "bound_noise_m_s3", "dhat_dominant_hz")
WELCH_SIGNALS = ("d_hat", "depth_error", "gamma")  # keys of TrialResult.welch
DOMINANT_BAND_HZ = (0.05, 2.0)  # where "the dominant d̂ mode" is looked for


@dataclass(frozen=True, eq=False)
class TrialResult:
    """Everything computed for one trial."""

    trial: Trial
    error: TrackingError
    portrait: PhasePortrait
    bounds: Eq8Bounds
    metrics: Tracking
    energy: Energy
    dhat: dhat_mod.Dhat | None
    spectrum: Spectrum | None
    profile_line_amplitude: float  # |d̂| spectrum at 1/PROF_PERIOD (NaN without a period)
    waves: WaveMotion | None
    checks: tuple[EstimateCheck, ...]
    welch: dict[str, WelchSpectrum] = field(default_factory=dict)  # WELCH_SIGNALS
    rate_limit_share: float = math.nan  # loops at the stepper's rate limit (40 Hz logs)

    @property
    def key(self) -> str:
        return f"{self.trial.experiment}/{self.trial.controller}/{self.trial.name}"

    def row(self) -> dict[str, object]:
        """The flat record of metrics.json's ``trials`` (schema in docs/analysis.md)."""
        t, m, b, e = self.trial, self.metrics, self.bounds, self.energy
        row: dict[str, object] = {
            "trial": t.name, "controller": t.controller, "experiment": t.experiment,
            "source": t.source, "kind": t.kind, "personality": t.personality,
            "duration_s": m.duration_s, "rms_error_m": m.rms_error_m,
            "steady_state_error_m": m.steady_state_error_m,
            "steady_state_rms_m": m.steady_state_rms_m, "settling_time_s": m.settling_time_s,
            "iae_m_s": m.iae_m_s, "overshoot_m": m.overshoot_m,
            "overshoot_frac": m.overshoot_frac,
            "energy": e.e_motor_rad2_s, "energy_gear_rad2_s": e.e_gear_rad2_s,
            "energy_rate_hz": e.rate_hz, "energy_loop_rad2_s": e.e_loop_motor_rad2_s,
            "energy_source_rate_hz": e.source_rate_hz, "gear_travel_deg": e.travel_gear_deg,
            "rate_limit_share": self.rate_limit_share,
            "bound_m_s3": b.bound_m_s3, "bound_noise_m_s3": b.bound_noise_m_s3,
            "bound_from_s": b.t_from_s,
            "eq8_residual_rms_m_s3": b.residual_rms_m_s3,
            "fixed_point_m": self.portrait.fixed_point_m,
            "dhat_source": self.dhat.source if self.dhat else None,
            "dhat_rate_hz": self.dhat.fs_hz if self.dhat else None,
            "dhat_aliased": self.dhat.aliased if self.dhat else None,
            "dhat_peaks_hz": self.spectrum.peak_freqs_hz if self.spectrum else [],
            "dhat_peak_amplitudes_n_s": [p.amplitude for p in self.spectrum.peaks]
            if self.spectrum else [],
            "dhat_df_hz": self.spectrum.df_hz if self.spectrum else None,
            "dhat_profile_line_n_s": self.profile_line_amplitude,
            "notes": list(t.notes),
        }
        if self.dhat is not None and self.dhat.aliased and self.spectrum is not None:
            row["dhat_peak_aliases_hz"] = [list(dhat_mod.aliases_hz(f, self.dhat.fs_hz))
                                           for f in self.spectrum.peak_freqs_hz]
        if self.dhat is not None and self.dhat.check is not None:
            c = self.dhat.check
            row.update({"dhat_replay_rms_diff_n_s": c.rms_diff_n_s,
                        "dhat_replay_max_diff_n_s": c.max_abs_diff_n_s,
                        "dhat_logged_rms_n_s": c.rms_logged_n_s, "dhat_logged_n": c.n})
        row["dhat_dominant_hz"] = self.dominant_dhat_hz()
        for name, w in self.welch.items():
            row[f"{name}_welch_peaks_hz"] = w.peak_freqs_hz
            row[f"{name}_welch_dof"] = w.dof
        for c in self.checks:
            row[f"check_{c.name}_rms_diff"] = c.rms_diff
            row[f"check_{c.name}_corr"] = c.correlation
        if self.waves is not None:
            w = self.waves
            row.update({"wave_vertical_amplitude_m": w.vertical_amplitude_m,
                        "wave_period_s": w.vertical_period_s,
                        "wave_pressure_depth_amplitude_m": w.pressure_depth_amplitude_m,
                        "wave_horizontal_amplitude_m": w.horizontal_amplitude_m,
                        "wave_drift_m_s": w.drift_m_s})
        return row

    def dominant_dhat_hz(self) -> float:
        """Frequency of the largest Welch amplitude of d̂ in DOMINANT_BAND_HZ (NaN if d̂ ≡ 0
        or there is none)."""
        w = self.welch.get("d_hat")
        if w is None or not np.any(w.psd > 0):
            return math.nan
        return w.dominant_hz(*DOMINANT_BAND_HZ)


@dataclass(frozen=True, eq=False)
class Report:
    """All trials' results and the summary tables."""

    results: tuple[TrialResult, ...]
    by_controller: dict[str, dict[str, MeanStd]]
    by_experiment: dict[str, dict[str, MeanStd]]
    by_experiment_controller: dict[str, dict[str, MeanStd]]
    compensated: dict[str, float]  # experiment -> 1 − ε̂/(m⁻¹|d|)^ (eq. 8 bounds)
    differentiator: Differentiator
    distributions: dict[str, dict[str, Distribution]] = field(default_factory=dict)
    welch_groups: dict[str, dict[str, WelchSpectrum]] = field(default_factory=dict)
    energy_unit: str = ANGLE_UNIT
    fitted: tuple = ()  # analysis.residual.FitResidual per measured dive (report --sim)
    fleets: tuple[Any, ...] = ()  # analysis.fleet.FleetDive per fleet folder (report.run)


def _on_board_checks(trial: Trial, te: TrackingError, dh: dhat_mod.Dhat | None
                     ) -> tuple[EstimateCheck, ...]:
    """Our ż against the logged observer ż (2 Hz records), and our σ against the
    on-board σ of the replayed law (40 Hz), where they exist."""
    out = []
    rec = trial.records_2hz
    if rec is not None and trial.samples_40hz is not None and "zdot_m_s" in rec.columns:
        out.append(check_against("zdot", te.t_s, te.zdot_m_s, rec["t_s"].to_numpy(float),
                                 rec["zdot_m_s"].to_numpy(float)))
    if dh is not None and dh.replay is not None:
        f = dh.replay
        out.append(check_against("sigma", te.t_s, te.sigma_m_s2, f["t_s"].to_numpy(float),
                                 f["sigma_m_s2"].to_numpy(float)))
    return tuple(c for c in out if c is not None)


def analyse_trial(trial: Trial, diff: Differentiator = DEFAULT_DIFF) -> TrialResult:
    """The per-trial chain (see module doc)."""
    t, z = trial.depth()
    te = tracking_error(t, z, trial.params, diff)
    kind = int(trial.params.get("PROF_KIND", Profile.HOLD))
    step_like = kind in (Profile.HOLD, Profile.ISOBAR)
    met = tracking(te.t_s, te.z_m, te.z_d_m, step_like)
    t_from = met.settling_time_s if math.isfinite(met.settling_time_s) else te.t_s[-1] / 2
    bounds = eq8_bounds(te, t_from, diff)
    tg, g = trial.gamma()
    energy = motor_energy(tg, g)
    dh = dhat_mod.dhat(trial.records_2hz, trial.samples_40hz, trial.params, trial.personality)
    period = profile_period_s(trial.params)
    spec = None
    line = math.nan
    if dh is not None and dh.t_s.size >= 8:
        spec = amplitude_spectrum(dh.d_hat_n_s, dh.fs_hz, period)
        if period:
            k = int(round(1.0 / period / spec.df_hz))
            line = float(spec.amplitude[k]) if k < spec.amplitude.size else math.nan
    waves = None
    if kind == Profile.ISOBAR or trial.experiment == "waves":
        waves = wave_motion(t, z, trial.truth)
    return TrialResult(trial, te, from_tracking(te), bounds, met, energy, dh, spec, line,
                       waves, _on_board_checks(trial, te, dh), _welch(te, tg, g, dh),
                       rate_limited_share(tg, g, float(trial.params.get("ACT_STEP_RATE",
                                                                        2500.0))))


def _welch(te: TrackingError, t_gamma: np.ndarray, gamma: np.ndarray,
           dh: dhat_mod.Dhat | None) -> dict[str, WelchSpectrum]:
    """Welch spectra (analysis.welch) of d̂, of z̃ and of γ, where the record is long enough."""
    out: dict[str, WelchSpectrum] = {}
    fs_g = 1.0 / sample_interval_s(t_gamma)
    for name, x, fs, unit in (("d_hat", None if dh is None else dh.d_hat_n_s,
                               None if dh is None else dh.fs_hz, "N/s"),
                              ("depth_error", te.e_m, 1.0 / te.dt_s, "m"),
                              ("gamma", gamma, fs_g, "deg")):
        if x is None or fs is None or np.asarray(x).size < 16:
            continue
        try:
            out[name] = welch_spectrum(x, fs, name, unit)
        except SignalError:
            continue
    return out


def compensation(results: Sequence[TrialResult]) -> dict[str, float]:
    """Per experiment: 1 − mean ε̂(AFFL) / mean m⁻¹|d|(FL), from the portrait bounds."""
    out: dict[str, float] = {}
    for exp in sorted({r.trial.experiment for r in results}):
        eps = mean_std(r.bounds.bound_m_s3 for r in results
                       if r.trial.experiment == exp and r.trial.controller == "AFFL").mean
        d = mean_std(r.bounds.bound_m_s3 for r in results
                     if r.trial.experiment == exp and r.trial.controller == "FL").mean
        out[exp] = compensated_share(eps, d)
    return out


def analyse(trials: Sequence[Trial], diff: Differentiator = DEFAULT_DIFF) -> Report:
    """Analyse every trial and summarise per controller and experiment."""
    results = tuple(analyse_trial(t, diff) for t in trials)
    return summarise(results, diff)


def summarise(results: Sequence[TrialResult], diff: Differentiator = DEFAULT_DIFF) -> Report:
    """The report of already analysed trials (summaries over groups)."""
    results = tuple(results)
    rows = [r.row() for r in results]
    return Report(results, group_stats(rows, SUMMARY_KEYS, ("controller",)),
                  group_stats(rows, SUMMARY_KEYS, ("experiment",)),
                  group_stats(rows, SUMMARY_KEYS, ("experiment", "controller")),
                  compensation(results), diff,
                  group_distributions(rows, SUMMARY_KEYS, ("experiment", "controller")),
                  group_welch((f"{r.trial.experiment}/{r.trial.controller}", r.welch)
                              for r in results))


def finite_or_none(x: object) -> object:
    """JSON-friendly: NaN/inf floats become None, numpy scalars plain Python."""
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, np.integer):
        return int(x)
    return x
