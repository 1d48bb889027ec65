"""The report's tables as plain rows (header + str cells), shared by every writer.

Numbers: tracking errors in mm (the differences the paper is about are millimetres),
energies in rad²/s; a single trial shows its value without "± 0", values that round to
zero show no sign. Groups of more than ``SMALL_MULTIPLES_MAX`` trials (campaigns) also
get a distribution table (median and 5–95 %), and the per-trial table is cut to its
first rows in the recording (every trial is in metrics.json).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from analysis import plotdata
from analysis.fleet import FleetDive
from analysis.metrics import STEADY_TAIL_S, MeanStd, mean_std
from analysis.pipeline import Report
from analysis.plotdata import PAPER_ENERGY, paper_experiment
from analysis.welch import ALPHA, CONFIDENCE

TRIALS_SHOWN = 24  # rows of the per-trial table in the recording's markdown


@dataclass(frozen=True)
class Table:
    """A titled table of already formatted cells."""

    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""


def _unsigned_zero(text: str) -> str:
    """'-0', '-0.00' -> '0', '0.00' (a value that rounds to zero has no sign)."""
    if text.startswith("-") and not any(c in "123456789" for c in text.split("e")[0]):
        return text[1:]
    return text


def num(x: float | None, digits: int = 4) -> str:
    """A number in ``digits`` significant figures, '–' for missing."""
    if x is None or not math.isfinite(x):
        return "–"
    return _unsigned_zero(f"{x:.{digits}g}")


def fixed(x: float | None, decimals: int = 1) -> str:
    """A number with ``decimals`` decimals, '–' for missing, no '-0.0'."""
    if x is None or not math.isfinite(x):
        return "–"
    return _unsigned_zero(f"{x:.{decimals}f}")


def pm(s: MeanStd, scale: float = 1.0, digits: int = 3, std_digits: int = 1) -> str:
    """'mean ± std', the std in ``std_digits`` figures and the mean rounded to the same
    place; one trial: its value in ``digits`` figures; no trial: '–'."""
    if s.n == 0:
        return "–"
    mean, std = s.mean * scale, s.std * scale
    if s.n == 1 or not math.isfinite(std) or std == 0:
        return num(mean, digits)
    e = math.floor(math.log10(std)) - (std_digits - 1)  # the std's last shown digit
    if -6 <= e <= 0:
        return f"{fixed(mean, -e)} ± {fixed(std, -e)}"
    if e > 0 and abs(mean) < 1e5:
        return f"{fixed(round(mean, -e), 0)} ± {fixed(round(std, -e), 0)}"
    return f"{num(mean, digits)} ± {num(std, std_digits)}"


def spread(values: Iterable[float | None], scale: float = 1.0, digits: int = 3) -> str:
    """'median [5 %, 95 %]' over the finite values."""
    v = np.array([x for x in values if x is not None and math.isfinite(x)], float) * scale
    if v.size == 0:
        return "–"
    lo, med, hi = np.percentile(v, plotdata.BAND_PERCENTILES)
    return f"{num(med, digits)} [{num(lo, digits)}, {num(hi, digits)}]"


def _split(group: str) -> tuple[str, str]:
    exp, ctrl = group.split("/", 1)
    return exp, ctrl


def summary_table(report: Report) -> Table:
    """Per experiment and controller: mean ± std of the tracking metrics (n trials)."""
    rows = []
    for g in plotdata.group_keys(report):
        st = report.by_experiment_controller[g]
        exp, ctrl = _split(g)
        rows.append((exp, ctrl, str(st["rms_error_m"].n), pm(st["rms_error_m"], 1000),
                     pm(st["steady_state_error_m"], 1000), pm(st["steady_state_rms_m"], 1000),
                     pm(st["settling_time_s"]), pm(st["overshoot_m"], 1000),
                     pm(st["bound_m_s3"]), pm(st["energy"])))
    return Table("Tracking per experiment and controller (mean ± std over trials)",
                 ("experiment", "controller", "n", "RMS z̃ [mm]", "steady z̃ mean [mm]",
                  "steady z̃ RMS [mm]", "settling [s]", "overshoot [mm]",
                  "ε̂ (AFFL) or m⁻¹·|d| (FL) [m/s³]", "E [rad²/s]"), tuple(rows),
                 "steady: the last 20 s; ε̂ and m⁻¹·|d|: the eq. 19–20 bound read off the "
                 "phase portrait after settling")


def distribution_table(report: Report) -> Table | None:
    """Median [5 %, 95 %] per experiment and controller, when a group is a campaign."""
    by: dict[str, list] = {}
    for r in report.results:
        by.setdefault(f"{r.trial.experiment}/{r.trial.controller}", []).append(r)
    if not any(plotdata.as_band(len(rs)) for rs in by.values()):
        return None
    rows = []
    for g in plotdata.group_keys(report):
        rs = by[g]
        exp, ctrl = _split(g)
        rows.append((exp, ctrl, str(len(rs)),
                     spread((r.metrics.rms_error_m for r in rs), 1000),
                     spread((r.metrics.steady_state_error_m for r in rs), 1000),
                     spread(r.metrics.settling_time_s for r in rs),
                     spread(r.energy.e_motor_rad2_s for r in rs)))
    return Table("Distribution over trials: median [5 %, 95 %]",
                 ("experiment", "controller", "n", "RMS z̃ [mm]", "steady z̃ mean [mm]",
                  "settling [s]", "E [rad²/s]"), tuple(rows))


def trials_table(report: Report, limit: int | None = None) -> Table:
    """One row per trial (the first ``limit`` rows when given)."""
    rows = []
    shown = report.results if limit is None else report.results[:limit]
    for r in shown:
        m, t = r.metrics, r.trial
        peaks = ", ".join(f"{f:.3f}" for f in (r.spectrum.peak_freqs_hz[:3] if r.spectrum
                                                 else [])) or "–"
        rows.append((t.experiment, t.controller, t.name, fixed(m.duration_s, 1),
                     num(m.rms_error_m * 1000, 3), fixed(m.steady_state_error_m * 1000, 2),
                     fixed(m.settling_time_s, 1), num(m.iae_m_s, 3),
                     num(r.energy.e_motor_rad2_s), peaks))
    left = len(report.results) - len(shown)
    return Table("Trials", ("experiment", "controller", "trial", "duration [s]",
                            "RMS z̃ [mm]", "steady z̃ [mm]", "settling [s]", "IAE [m·s]",
                            "E [rad²/s]", "d̂ peaks [Hz]"), tuple(rows),
                 f"{left} more {plotdata.trials_word(left)} in metrics.json" if left else "")


def energy_table(report: Report) -> Table:
    """Ē per experiment and controller (eq. 22) beside the paper's values, with the
    AFFL/FL ratio — the figure comparable with the paper (units of γ aside)."""
    rows = []
    for g in plotdata.group_keys(report):
        st = report.by_experiment_controller[g]
        exp, ctrl = _split(g)
        paper = PAPER_ENERGY.get((paper_experiment(exp), ctrl))
        rows.append((exp, ctrl, str(st["energy"].n), pm(st["energy"]),
                     pm(st["energy_gear_rad2_s"]), num(paper) if paper else "–",
                     fixed(plotdata.energy_ratio(report, exp), 2),
                     fixed(plotdata.paper_ratio(exp), 2)))
    return Table("Motor energy E = ∫γ̇² dt (eq. 22)",
                 ("experiment", "controller", "n", "Ē, γ = motor angle [rad²/s]",
                  "Ē, γ = gear angle [rad²/s]", "paper's Ē", "AFFL/FL", "paper AFFL/FL"),
                 tuple(rows), ENERGY_NOTE)


def compensation_table(report: Report) -> Table:
    """Per experiment: ε̂ (AFFL), m⁻¹|d| (FL) from the portraits and the share compensated."""
    rows = []
    for exp in plotdata.experiments(report):
        share = report.compensated[exp]
        eps = mean_std(r.bounds.bound_m_s3 for r in report.results
                       if r.trial.experiment == exp and r.trial.controller == "AFFL")
        d = mean_std(r.bounds.bound_m_s3 for r in report.results
                     if r.trial.experiment == exp and r.trial.controller == "FL")
        rows.append((exp, pm(eps), pm(d), "–" if not math.isfinite(share)
                     else f"{fixed(100 * share, 0)} %"))
    return Table("Modelling error read off the phase portraits (eqs. 8, 19, 20)",
                 ("experiment", "ε̂ AFFL [m/s³]", "m⁻¹·|d| FL [m/s³]", "compensated"),
                 tuple(rows), "paper: |d| ≤ 0.05, |ε| ≤ 0.01, about 80 % compensated")


def waves_table(report: Report) -> Table | None:
    """Wave motion per trial, where any trial has one."""
    rows = []
    for r in report.results:
        if r.waves is None:
            continue
        w = r.waves
        rows.append((r.trial.experiment, r.trial.controller, r.trial.name,
                     num(w.vertical_period_s, 3), num(w.vertical_amplitude_m * 1000, 3),
                     num(w.pressure_depth_amplitude_m * 1000, 3),
                     num(w.horizontal_amplitude_m * 1000, 3), num(w.drift_m_s * 1000, 3),
                     "truth" if w.from_truth else "logged depth"))
    if not rows:
        return None
    return Table("Motion on waves", ("experiment", "controller", "trial", "period [s]",
                                     "vertical amp. [mm]", "pressure-depth amp. [mm]",
                                     "horizontal amp. [mm]", "drift [mm/s]", "from"),
                 tuple(rows))


def fleet_table(f: FleetDive) -> Table:
    """One fleet dive: each agent's start offset and metrics, then the fleet's spread."""
    rows = [(a.name, f"{a.offset_s * 1e3:.1f}", num(a.rms_error_m * 100, 3),
             num(a.steady_state_error_m * 100, 3), num(a.settling_time_s, 3),
             num(a.overshoot_m * 100, 3), num(a.energy, 3)) for a in f.agents]
    start = "–" if f.start_spread_s is None else f"{f.start_spread_s * 1e3:.1f}"
    rows.append(("spread", start, "", "", "", "", ""))
    title = (f"Fleet {f.name} ({f.aligned_by}): depth spread max {num(f.max_spread_m * 100, 3)}"
             f" cm, RMS {num(f.rms_spread_m * 100, 3)} cm, last {STEADY_TAIL_S:g} s "
             f"{num(f.steady_spread_m * 100, 3)} cm")
    return Table(title, ("agent", "start +ms", "RMS z̃ [cm]", "steady z̃ [cm]",
                         "settling [s]", "overshoot [cm]", "E [rad²/s]"), tuple(rows))


def all_tables(report: Report, trials_limit: int | None = None) -> list[Table]:
    """Every table in report order."""
    out = [summary_table(report)]
    d = distribution_table(report)
    if d is not None:
        out.append(d)
    out += [compensation_table(report), energy_table(report)]
    w = waves_table(report)
    if w is not None:
        out.append(w)
    out += [t for t in (welch_table(report), fitted_table(report)) if t is not None]
    out.append(trials_table(report, trials_limit))
    out.extend(fleet_table(f) for f in report.fleets)
    return out


def md_cell(text: str) -> str:
    """A markdown table cell: '|' escaped, no line breaks."""
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def markdown(table: Table) -> str:
    """A GitHub-style markdown table with its title (cells escaped, counts checked)."""
    n = len(table.header)
    assert all(len(r) == n for r in table.rows), table.title
    lines = [f"### {table.title}", "", "| " + " | ".join(map(md_cell, table.header)) + " |",
             "|" + "---|" * n]
    lines += ["| " + " | ".join(map(md_cell, row)) + " |" for row in table.rows]
    if table.note:
        lines += ["", table.note]
    return "\n".join(lines) + "\n"


def metrics_markdown(report: Report) -> str:
    """Markdown of every table but energy (the per-trial table cut to TRIALS_SHOWN rows)."""
    note = plotdata.paper_personality_note(report)
    parts = [markdown(t) for t in all_tables(report, TRIALS_SHOWN)
             if t.title != energy_table(report).title]
    head = "# ADA analysis report\n\n" + (f"**Note.** {note}\n\n" if note else "")
    return head + "\n".join(parts)


def energy_markdown(report: Report) -> str:
    """Markdown of the energy table with the note on γ."""
    return markdown(energy_table(report))


ENERGY_NOTE = (
    "γ is the motor angle as the paper defines it: 256 × the logged gear-wheel angle, in "
    "radians; γ̇ by forward differences at the common 2 Hz of every log (the EEPROM "
    "instants), so one dive has one E whichever log it is read from; the every-loop "
    "(40 Hz) figure is reported beside it in metrics.json. The paper's Ē ≈ 26 does not "
    "state its unit of γ or its rate, so compare the AFFL/FL ratio (paper: 0.98 holding, "
    "1.01 sine); our numbers are not tuned to match (see docs/analysis.md).")


# --- rows for the results of issue 12 (Welch peaks, the d̂ source, the fitted
# simulator): the minimal tables that make them visible; the look is viz's.


def welch_table(report: Report) -> Table | None:
    """Per experiment and controller: the significant peaks of the averaged Welch spectra
    of d̂, z̃ and γ, with the degrees of freedom and where d̂ came from."""
    rows = []
    for g in (k for k in plotdata.group_keys(report) if k in report.welch_groups):
        sig = report.welch_groups[g]
        exp, ctrl = g.split("/", 1)
        srcs = sorted({f"{r.dhat.source} {r.dhat.fs_hz:g} Hz" + (" (aliased)" if
                       r.dhat.aliased else "") for r in report.results
                       if f"{r.trial.experiment}/{r.trial.controller}" == g and r.dhat})
        cells = []
        for name in ("d_hat", "depth_error", "gamma"):
            w = sig.get(name)
            cells.append("–" if w is None else (", ".join(f"{p.freq_hz:.3f}" for p in w.peaks[:3])
                                                or "none") + f" (ν {w.dof:.0f})")
        rows.append((exp, ctrl, ", ".join(srcs) or "–", *cells))
    if not rows:
        return None
    return Table(f"Welch spectra: significant peaks [Hz] ({100 * CONFIDENCE:g} % intervals; "
                 f"false-alarm probability {ALPHA:g} over the band)",
                 ("experiment", "controller", "d̂ from", "d̂ peaks", "z̃ peaks", "γ peaks"),
                 tuple(rows))


def fitted_table(report: Report) -> Table | None:
    """Measured dives against the fitted simulator's (``analyse report --sim``)."""
    if not report.fitted:
        return None
    rows = tuple((f.trial, num(100 * f.rms_depth_m, 3), num(100 * f.max_depth_m, 3),
                  num(f.rms_gamma_deg, 3), num(100 * f.ss_error_diff_m, 3),
                  num(f.settling_diff_s, 3), num(100 * f.rms_error_diff_m, 3),
                  num(f.energy_ratio, 3)) for f in report.fitted)
    return Table("Measured against the fitted simulator (same start and plan)",
                 ("trial", "RMS Δz [cm]", "max |Δz| [cm]", "RMS Δγ [deg]",
                  "Δ steady z̃ [cm]", "Δ settling [s]", "Δ RMS z̃ [cm]", "E_sim/E_meas"), rows)
