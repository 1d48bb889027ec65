"""``metrics.json``: ``{"trials": [...], "summary": {...}}`` (schema in docs/analysis.md)."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

from analysis import welch
from analysis.atomic import write_bytes
from analysis.campaign import Distribution
from analysis.energy import COMMON_RATE_HZ
from analysis.metrics import MeanStd
from analysis.pipeline import DOMINANT_BAND_HZ, Report, finite_or_none

SCHEMA = 2


def _clean(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return finite_or_none(x)


def _stats(groups: dict[str, dict[str, MeanStd]]) -> dict[str, Any]:
    return {g: {k: {"mean": s.mean, "std": s.std, "n": s.n} for k, s in stats.items()}
            for g, stats in groups.items()}


def _dists(groups: dict[str, dict[str, Distribution]]) -> dict[str, Any]:
    return {g: {k: {"median": s.median, "p5": s.p5, "p95": s.p95, "n": s.n}
                for k, s in stats.items()} for g, stats in groups.items()}


def _welch_groups(report: Report) -> dict[str, Any]:
    return {g: {name: {"dof": w.dof, "records": w.records, "df_hz": w.df_hz,
                       "significant_peaks_hz": w.peak_freqs_hz,
                       "significant_peak_amplitudes": [p.amplitude for p in w.peaks],
                       "dominant_hz": w.dominant_hz(*DOMINANT_BAND_HZ), "unit": w.unit}
                for name, w in sig.items()} for g, sig in report.welch_groups.items()}


def to_dict(report: Report) -> dict[str, Any]:
    """The JSON document as a dict (NaN -> null)."""
    d = report.differentiator
    doc = {
        "schema": SCHEMA,
        "trials": [r.row() for r in report.results],
        "fleets": [f.row() for f in report.fleets],  # docs/fleet.md
        "summary": {
            "by_controller": _stats(report.by_controller),
            "by_experiment": _stats(report.by_experiment),
            "by_experiment_controller": _stats(report.by_experiment_controller),
            "compensated_share": report.compensated,
            "distributions": _dists(report.distributions),
            "welch_by_experiment_controller": _welch_groups(report),
            "fitted_simulator": [asdict(f) for f in report.fitted],
            "conventions": {
                "differentiator": f"Savitzky-Golay, window {d.window_s:g} s, "
                                  f"polyorder {d.polyorder}",
                "spectrum": "one-sided amplitude, mean removed, Hann, 2/sum(w), "
                            "trimmed to whole profile periods, peaks >= 3 df",
                "dhat_source": "replay = the control law replayed over the 40 Hz depth "
                               "(exact, 40 Hz); logged = the log's own d_hat, used only "
                               "without 40 Hz depth (2 Hz: aliased, no anti-alias filter; "
                               "dhat_peak_aliases_hz lists what folds onto each peak)",
                "welch": f"Welch, Hann segments of {welch.SEGMENT_S:g} s, 50 % overlap, "
                         f"first {welch.SKIP_S:g} s skipped, {100 * welch.CONFIDENCE:g} % "
                         "chi-square intervals; a peak is significant above the running-"
                         f"median floor at a total false-alarm probability of {welch.ALPHA:g} "
                         "(Bonferroni over the bins)",
                "energy": f"E = sum((dgamma/dt)^2) dt at {COMMON_RATE_HZ:g} Hz (the EEPROM "
                          "instants, the same for every log of a dive), gamma = motor angle "
                          "= 256 x gear angle [rad], E in rad^2/s (eq. 22); "
                          "energy_loop_rad2_s: the same at every 25 ms loop (40 Hz logs)",
                "rate_limit_share": "share of 25 ms loops with |steps| >= floor(ACT_STEP_RATE"
                                    " x 25 ms) (40 Hz logs)",
                "bound_m_s3": "max(lambda^3 max|e|, lambda^2 max|edot|/2) of the smoothed "
                              "error after settling (eqs. 19-20): eps (AFFL) or |d|/m (FL); "
                              "bound_noise_m_s3 = what sensor noise alone gives",
            },
        },
    }
    return _clean(doc)


def write(report: Report, path: str | Path) -> Path:
    """Write metrics.json atomically."""
    text = json.dumps(to_dict(report), indent=2, allow_nan=False) + "\n"
    return write_bytes(path, text.encode("utf-8"))
