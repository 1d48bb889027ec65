"""d̂ spectrum panels (paper Fig. 9) and the energy panel (eq. 22), both on log axes.

Spectra: one panel per controller that has a d̂ (frequency in Hz, |d̂| in N/s on a log
axis), the profile and wave lines marked, the strongest peaks labelled, the bins below
3Δf (ignored by the peak finder) shaded, the source of d̂ in the title; a controller
whose d̂ ≡ 0 gets one sentence instead of an empty panel. A spectrum kind with a
confidence interval (``plotdata.Curve.lower/upper``) is drawn as a band around its line.
"""

from __future__ import annotations

import math

import numpy as np
import rerun as rr

from analysis import plotdata as pd_
from analysis.pipeline import Report, TrialResult
from analysis.rerun_axes import ROW_PX, Axes, Entity, padded
from analysis.rerun_panels import (
    FIG,
    Panel,
    Row,
    Tab,
    TextPanel,
    panel,
    safe,
    series_entities,
    slot_px,
)
from analysis.tables import energy_markdown, num

MARKER_RGBA = {"profile": (255, 214, 10, 255), "waves": (120, 255, 120, 255)}
IGNORED_RGBA = (120, 120, 120, 70)
PEAK_RGBA = (235, 235, 235, 255)
Legend = list[tuple[str, tuple[int, int, int, int]]]


def spectra_tab(experiment: str, groups: dict[str, list[TrialResult]]) -> Tab | None:
    """Spectrum panels stacked, the controllers without d̂ in a line of text below."""
    with_d = {c: rs for c, rs in groups.items() if any(pd_.spectrum_curve(r) for r in rs)}
    zero = [c for c in groups if c not in with_d]
    if not with_d and not zero:
        return None
    text_share = 0.14 if zero else 0.0
    rows = []
    if with_d:
        curves = [cv for rs in with_d.values() for r in rs
                  if (cv := pd_.spectrum_curve(r)) is not None]
        y_lim = pd_.log_range(np.concatenate([c.amplitude for c in curves]))
        f_max = max(float(c.freq_hz[-1]) for c in curves)
        share = (1.0 - text_share) / len(with_d)
        for ctrl, rs in with_d.items():
            rows.append(Row(share, [(1.0, _spectrum(experiment, ctrl, rs, list(with_d),
                                                    y_lim, f_max, share))]))
    if zero:
        text = "\n\n".join(pd_.zero_dhat_text(c, groups[c], "d_hat") for c in zero)
        rows.append(Row(max(text_share, 0.2) if not with_d else text_share, [(1.0, TextPanel(
            f"{FIG}/{safe(experiment)}/spectrum/no_dhat", "controllers without d_hat", text))]))
    return Tab(f"{experiment} · d_hat spectra", rows)


def _spectrum(experiment: str, ctrl: str, rs: list[TrialResult], ctrls: list[str],
              y_lim: tuple[float, float], f_max: float, share: float) -> Panel:
    rs = [r for r in rs if pd_.spectrum_curve(r) is not None]
    first = rs[0]
    s = first.spectrum
    assert s is not None
    title = (f"{ctrl} — one-sided amplitude spectrum of d_hat, {pd_.n_trials(len(rs))}; "
             f"d_hat {pd_.dhat_source(first)}, Hann, Δf = {s.df_hz:.4g} Hz")
    ax = Axes((0.0, f_max), y_lim, "frequency f [Hz]", "|d_hat| [N/s], log", title,
              slot_px(share, 1.0), y_log=True, left_chars=5)
    legend: Legend = []
    data: list[Entity] = [("ignored", ax.fill(0.0, 3 * s.df_hz, IGNORED_RGBA))]
    legend.append(("< 3Δf: not searched", (170, 170, 170, 255)))

    def xy(r: TrialResult) -> tuple[np.ndarray, np.ndarray]:
        c = pd_.spectrum_curve(r)
        assert c is not None
        return c.freq_hz, c.amplitude

    for i, r in enumerate(rs[:pd_.SMALL_MULTIPLES_MAX]):
        c = pd_.spectrum_curve(r)
        if c is not None and c.lower is not None and c.upper is not None:
            data.append((f"ci/{i}", ax.band(c.freq_hz, c.lower, c.upper,
                                            pd_.rgba8(pd_.base_rgb(ctrl, ctrls), 0.25))))
    data += series_entities(ax, ctrl, rs, ctrls, xy, legend)
    for m in pd_.spectrum_markers(rs):
        data.append((f"marker/{m.kind}", ax.vline(m.freq_hz, MARKER_RGBA[m.kind], 1.6)))
        legend.append((f"{m.label} = {m.freq_hz:.3g} Hz", MARKER_RGBA[m.kind]))
    data += _peaks(ax, first)
    return panel(f"{FIG}/{safe(experiment)}/spectrum/{safe(ctrl)}",
                 f"{experiment}: {ctrl} |d_hat| spectrum [N/s] vs f [Hz]", ax,
                 data + ax.legend(legend))


def _peaks(ax: Axes, r: TrialResult) -> list[Entity]:
    """▼ over the strongest peaks of one trial, labelled with their frequency."""
    s = r.spectrum
    if s is None or not s.peaks:
        return []
    ps = pd_.labelled_peaks(s.peaks, ax.x_lim[1])
    if not ps:
        return []
    fx = ax.fx(np.array([p.bin_freq_hz for p in ps]))
    fy = ax.fy(np.array([p.bin_amplitude for p in ps])) - 22.0 / ax.px
    return [("peaks", rr.Points2D(np.column_stack([fx, fy]), radii=[-3.0], colors=[PEAK_RGBA],
                                  labels=[f"{p.freq_hz:.3f} Hz" for p in ps],
                                  show_labels=True, draw_order=40.0))]


def energy_tab(report: Report) -> Tab:
    """E of every trial (dots), each group's median (bar) and 5–95 % (whisker) on a log
    axis; the AFFL/FL ratio against the paper's; the energy table beside it."""
    cats = [(exp, ctrl, rs) for exp in pd_.experiments(report)
            for ctrl, rs in pd_.groups(report, exp).items()]
    vals = np.concatenate([[r.energy.e_motor_rad2_s for r in rs] for _, _, rs in cats])
    y_lim = pd_.log_range(vals, max_decades=12.0)
    ticks = [(float(i), f"{exp} {ctrl}") for i, (exp, ctrl, _) in enumerate(cats)]
    rates = "/".join(f"{x:g}" for x in sorted({round(r.energy.rate_hz, 3)
                                              for _, _, rs in cats for r in rs}))
    ax = Axes(padded(0.0, len(cats) - 1.0, 0.5 / max(len(cats) - 1, 1), 1.0), y_lim,
              "experiment and controller", "E [rad²/s], log", "Motor energy E = ∫(dγ/dt)² dt "
              f"(eq. 22), γ = motor angle at {rates} Hz; dots: trials, bar: median",
              slot_px(1.0, 0.5),
              y_log=True, left_chars=5, x_ticks=ticks)
    data: list[Entity] = []
    ctrls = sorted({c for _, c, _ in cats})
    rng = np.random.default_rng(0)
    for i, (exp, ctrl, rs) in enumerate(cats):
        e = np.array([r.energy.e_motor_rad2_s for r in rs])
        rgba = pd_.rgba8(pd_.base_rgb(ctrl, ctrls))
        jitter = rng.uniform(-0.18, 0.18, e.size) if e.size > 1 else np.zeros(1)
        data.append((f"trials/{safe(exp)}/{safe(ctrl)}",
                     ax.points(i + jitter, e, rgba, 7.0 if e.size <= 50 else 4.0, order=30.0)))
        lo, med, hi = np.percentile(e, pd_.BAND_PERCENTILES)
        half = 0.3
        data.append((f"median/{safe(exp)}/{safe(ctrl)}",
                     ax.line(np.array([i - half, i + half]), np.array([med, med]),
                             (255, 255, 255, 200), 1.5, f"median {num(med)}")))
        data.append((f"median_label/{safe(exp)}/{safe(ctrl)}",
                     ax.text(float(ax.fx(i)), float(ax.fy(med)) + 8 / ax.px, num(med, 3))))
        if e.size > pd_.SMALL_MULTIPLES_MAX:
            data.append((f"spread/{safe(exp)}/{safe(ctrl)}",
                         ax.line(np.array([i, i]), np.array([lo, hi]), rgba, 2.0, "5–95 %")))
    for exp in pd_.experiments(report):
        ratio = pd_.energy_ratio(report, exp)
        idx = [i for i, (e, _, _) in enumerate(cats) if e == exp]
        if math.isfinite(ratio):
            paper = pd_.paper_ratio(exp)
            txt = f"AFFL/FL = {ratio:.3g}" + (f" (paper {paper:.2f})" if math.isfinite(paper)
                                              else "")
            data.append((f"ratio/{safe(exp)}", ax.text(float(ax.fx(np.mean(idx))),
                                                       -(ROW_PX + 4) / ax.px, txt)))
    plot = panel(f"{FIG}/energy/plot", "motor energy E [rad²/s] per trial and controller",
                 ax, data)
    table = TextPanel(f"{FIG}/energy/table", "energy table", energy_markdown(report))
    return Tab("energy", [Row(1.0, [(0.5, plot), (0.5, table)])])
