"""The paper's figures as matplotlib (Agg) PNG bytes: Figs. 5–11 and eq. 22 from a Report.

Every choice — grouping, colours, bands for campaigns, the steady-state window, the
eq. 19–20 sets, the marked spectral lines, log axes — comes from :mod:`analysis.plotdata`,
the same source as the Rerun recording's figures, so the two never disagree.
"""

from __future__ import annotations

import io
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from analysis import plotdata as pd_  # noqa: E402
from analysis.fleet import FleetDive  # noqa: E402
from analysis.pipeline import Report, TrialResult  # noqa: E402
from analysis.tables import fixed  # noqa: E402

DPI = 110
experiments = pd_.experiments
PROFILE_C, WAVES_C, BOUND_C, PAPER_C, FIXED_C = ("goldenrod", "tab:green", "goldenrod",
                                                 "0.55", "tab:pink")


def png(fig: Figure) -> bytes:
    """The figure as PNG bytes; the figure is closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    plt.close(fig)
    return buf.getvalue()


def _curves(ax: Axes, ctrl: str, rs: list[TrialResult], ctrls: list[str], xy_of) -> None:
    """One line per trial (shades of the controller's colour), or median + 5–95 % band."""
    if not pd_.as_band(len(rs)):
        for r, c, n in zip(rs, pd_.trial_rgbs(ctrl, len(rs), ctrls),
                           pd_.short_names([r.trial.name for r in rs]), strict=True):
            ax.plot(*pd_.thin(*xy_of(r)), color=c, lw=1.0, label=n)
        return
    cs = [xy_of(r) for r in rs]
    b = pd_.band([c[0] for c in cs], [c[1] for c in cs])
    base = pd_.base_rgb(ctrl, ctrls)
    ax.fill_between(b.t_s, b.low, b.high, color=base, alpha=0.3, lw=0, label="5–95 %")
    ax.plot(b.t_s, b.median, color=base, lw=1.6, label=f"median of {b.n}")


def _grid(n_cols: int, rows: int = 1, w: float = 5.4, h: float = 3.4, **kw):
    return plt.subplots(rows, n_cols, figsize=(w * n_cols, h * rows), squeeze=False,
                        layout="constrained", **kw)


def depth_figure(report: Report, experiment: str) -> bytes:
    """Depth (down) and setpoint per controller, and the steady-state error z̃ [mm] of
    the last 20 s below, on one scale per row (Figs. 5, 6)."""
    groups = pd_.groups(report, experiment)
    ctrls = list(groups)
    fig, axes = _grid(len(groups), 2, sharey="row")
    t0, t1 = pd_.steady_window([r for rs in groups.values() for r in rs])
    for i, (ctrl, rs) in enumerate(groups.items()):
        ax, zx = axes[0][i], axes[1][i]
        ax.plot(*pd_.thin(rs[0].error.t_s, rs[0].error.z_d_m), color="0.35", lw=1.8,
                label="setpoint $z_d$", zorder=1)
        _curves(ax, ctrl, rs, ctrls, lambda r: (r.error.t_s, r.error.z_m))
        ax.set_title(f"{experiment} — {ctrl}, {pd_.n_trials(len(rs))}")
        ax.set_xlabel("dive time t [s]")
        ax.legend(loc="lower right", fontsize=7, ncol=2)
        zx.axhline(0, color="0.35", lw=1.4)
        _curves(zx, ctrl, rs, ctrls, lambda r: (r.error.t_s[r.error.t_s >= t0],
                                                1000 * r.error.e_m[r.error.t_s >= t0]))
        mean_mm = 1000 * float(np.mean([r.metrics.steady_state_error_m for r in rs]))
        zx.set_title(f"steady state, last {t1 - t0:.0f} s: mean z̃ = {fixed(mean_mm, 2)} mm",
                     fontsize=9)
        zx.set_xlabel("dive time t [s]")
        for a in (ax, zx):
            a.grid(alpha=0.3)
    axes[0][0].set_ylabel("depth z [m] (down)")
    axes[1][0].set_ylabel("z̃ = z − z_d [mm] (deeper down)")
    axes[0][0].invert_yaxis()
    axes[1][0].invert_yaxis()
    return png(fig)


def _origin(ax: Axes) -> None:
    """⊙ at the desired state."""
    ax.plot(0, 0, "o", ms=11, mfc="white", mec="k", mew=1.4, zorder=5, label="⊙ desired state")
    ax.plot(0, 0, "o", ms=3, color="k", zorder=6)


def _sets(ax: Axes, ctrl: str, rs: list[TrialResult], scale: float, paper: bool) -> None:
    lam = pd_.lam(rs[0])
    eps = float(np.mean([r.bounds.bound_m_s3 for r in rs]))
    a, b = (scale * v for v in pd_.bound_box(eps, lam))
    what = "ε" if ctrl == "AFFL" else "m⁻¹|d|"
    ax.add_patch(plt.Rectangle((-a, -b), 2 * a, 2 * b, fill=False, ec=BOUND_C, lw=1.3,
                               label=f"eqs. 19–20, {what} = {eps:.3g} m/s³"))
    if paper and ctrl in pd_.PAPER_BOUND:
        pa, pb = (scale * v for v in pd_.bound_box(pd_.PAPER_BOUND[ctrl], lam))
        ax.add_patch(plt.Rectangle((-pa, -pb), 2 * pa, 2 * pb, fill=False, ec=PAPER_C, lw=1.0,
                                   ls="--", label=f"paper: {what} ≤ {pd_.PAPER_BOUND[ctrl]:g}"))


def phase_figure(report: Report, experiment: str) -> bytes:
    """Phase portraits z̃ (right) vs ż̃ (up) per controller with ⊙, the eq. 19–20 sets and
    the paper's, and a zoom on the steady-state set below (Figs. 7, 8)."""
    groups = pd_.groups(report, experiment)
    ctrls = list(groups)
    fig, axes = _grid(len(groups), 2, w=5.0, h=4.0, sharex="row", sharey="row")
    for i, (ctrl, rs) in enumerate(groups.items()):
        shown = rs[:pd_.SMALL_MULTIPLES_MAX]
        ax, zx = axes[0][i], axes[1][i]
        _curves(ax, ctrl, shown, ctrls, lambda r: (r.portrait.e_m, r.portrait.edot_m_s))
        ax.plot([r.portrait.e_m[0] for r in shown], [r.portrait.edot_m_s[0] for r in shown],
                "o", color="tab:green", ms=4, label="start")
        _sets(ax, ctrl, rs, 1.0, paper=True)
        _curves(zx, ctrl, shown, ctrls, lambda r: tuple(1000 * v for v in pd_.steady_part(r)))
        _sets(zx, ctrl, rs, 1000.0, paper=False)
        for a, k in ((ax, 1.0), (zx, 1000.0)):
            a.plot([k * r.portrait.fixed_point_m for r in rs],
                   [k * r.portrait.fixed_point_m_s for r in rs], "x", color=FIXED_C, ms=6,
                   label="steady mean")
            _origin(a)
            a.axhline(0, color="0.6", lw=0.6)
            a.axvline(0, color="0.6", lw=0.6)
            a.grid(alpha=0.3)
        ax.set_title(f"{experiment} — {ctrl}, {pd_.n_trials(len(rs), len(shown))}")
        ax.set_xlabel("tracking error z̃ [m]")
        ax.set_ylabel("error rate ż̃ [m/s]")
        ax.legend(fontsize=7, loc="best")
        zx.set_title("steady-state set (after settling)", fontsize=9)
        zx.set_xlabel("z̃ [mm]")
        zx.set_ylabel("ż̃ [mm/s]")
    return png(fig)


def spectrum_figure(report: Report, experiment: str) -> bytes | None:
    """|d̂| spectrum per controller with a d̂ (log amplitude), profile and wave lines
    marked, peaks labelled, < 3Δf shaded (Fig. 9); None when no trial has a d̂."""
    groups = {c: rs for c, rs in pd_.groups(report, experiment).items()
              if any(pd_.spectrum_curve(r) for r in rs)}
    if not groups:
        return None
    ctrls = list(groups)
    fig, axes = _grid(1, len(groups), w=9.0, h=3.2)
    for ax, (ctrl, rs) in zip(axes[:, 0], groups.items(), strict=True):
        rs = [r for r in rs if pd_.spectrum_curve(r) is not None]
        s = rs[0].spectrum
        assert s is not None
        ax.axvspan(0, 3 * s.df_hz, color="0.88", label="< 3Δf: not searched")
        _curves(ax, ctrl, rs, ctrls, lambda r: (pd_.spectrum_curve(r).freq_hz,
                                                pd_.spectrum_curve(r).amplitude))
        for m in pd_.spectrum_markers(rs):
            ax.axvline(m.freq_hz, color=PROFILE_C if m.kind == "profile" else WAVES_C, lw=1.4,
                       label=f"{m.label} = {m.freq_hz:.3g} Hz")
        f_max_hz = float(pd_.spectrum_curve(rs[0]).freq_hz[-1])
        for p in pd_.labelled_peaks(s.peaks, f_max_hz):
            ax.annotate(f"{p.freq_hz:.3f} Hz", (p.bin_freq_hz, p.bin_amplitude),
                        xytext=(0, 6), textcoords="offset points", ha="center", fontsize=7)
        ax.set_yscale("log")
        amps = np.concatenate([pd_.spectrum_curve(r).amplitude for r in rs])
        ax.set_ylim(*pd_.log_range(amps))
        ax.set_xlim(0, f_max_hz)
        ax.set_title(f"|d̂| — {experiment}, {ctrl}, {pd_.n_trials(len(rs))}; "
                     f"d̂ {pd_.dhat_source(rs[0])}, Hann, Δf = {s.df_hz:.4g} Hz", fontsize=9)
        ax.set_ylabel("amplitude [N/s]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    axes[-1, 0].set_xlabel("frequency f [Hz]")
    return png(fig)


def orbit_figure(report: Report) -> bytes | None:
    """x − drift vs true depth (down) from the simulator's truth, last ORBIT_S seconds,
    equal scales (Figs. 10–11); None without truth."""
    cells = [(exp, ctrl, [r for r in rs if pd_.orbit(r) is not None][:pd_.SMALL_MULTIPLES_MAX])
             for exp in pd_.experiments(report) for ctrl, rs in pd_.groups(report, exp).items()]
    cells = [c for c in cells if c[2]]
    if not cells:
        return None
    fig, axes = _grid(len(cells), 1, w=4.2, h=4.0)
    for ax, (exp, ctrl, rs) in zip(axes[0], cells, strict=True):
        _curves(ax, ctrl, rs, [c for _, c, _ in cells], pd_.orbit)
        ax.set_title(f"{exp} — {ctrl}")
        ax.set_xlabel("horizontal x − drift [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.invert_yaxis()
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("true depth [m] (down)")
    return png(fig)


def energy_figure(report: Report) -> bytes:
    """E per trial (dots) and its median per experiment and controller, log axis, with
    the AFFL/FL ratio beside the paper's."""
    cats = [(exp, ctrl, rs) for exp in pd_.experiments(report)
            for ctrl, rs in pd_.groups(report, exp).items()]
    ctrls = sorted({c for _, c, _ in cats})
    fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(cats)), 3.6), layout="constrained")
    rng = np.random.default_rng(0)
    for i, (_, ctrl, rs) in enumerate(cats):
        e = np.array([r.energy.e_motor_rad2_s for r in rs])
        ax.plot(i + (rng.uniform(-0.18, 0.18, e.size) if e.size > 1 else 0), e, "o",
                color=pd_.base_rgb(ctrl, ctrls), ms=4 if e.size > 50 else 6, alpha=0.8)
        lo, med, hi = np.percentile(e, pd_.BAND_PERCENTILES)
        ax.plot([i - 0.3, i + 0.3], [med, med], color="k", lw=1.6)
        ax.annotate(f"{med:.3g}", (i + 0.3, med), xytext=(3, 0), textcoords="offset points",
                    va="center", fontsize=7)
        if e.size > pd_.SMALL_MULTIPLES_MAX:
            ax.plot([i, i], [lo, hi], color="k", lw=1.0)
    for exp in pd_.experiments(report):
        ratio, paper = pd_.energy_ratio(report, exp), pd_.paper_ratio(exp)
        idx = [i for i, (e, _, _) in enumerate(cats) if e == exp]
        if math.isfinite(ratio):
            ax.annotate(f"AFFL/FL = {ratio:.3g}" + (f" (paper {paper:.2f})"
                                                    if math.isfinite(paper) else ""),
                        (float(np.mean(idx)), 1.0), xycoords=("data", "axes fraction"),
                        xytext=(0, -12), textcoords="offset points", ha="center", fontsize=8)
    energies = np.concatenate([[r.energy.e_motor_rad2_s for r in rs] for _, _, rs in cats])
    if np.any(energies > 0):  # a log axis only has room for energies above zero
        ax.set_yscale("log")
        ax.set_ylim(*pd_.log_range(energies, max_decades=12.0))
    ax.set_xticks(range(len(cats)), [f"{e}\n{c}" for e, c, _ in cats], fontsize=8)
    ax.set_ylabel("E = ∫γ̇² dt [rad²/s] (motor angle)")
    ax.grid(alpha=0.3, axis="y", which="both")
    return png(fig)


def fleet_figure(f: FleetDive) -> bytes:
    """A fleet's dive: every agent's depth on the common clock, and their spread."""
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(10, 5.2), sharex=True, layout="constrained",
                                  gridspec_kw={"height_ratios": (3, 1.3)})
    cmap = plt.get_cmap("tab10")
    for i, a in enumerate(f.agents):
        ax.plot(*pd_.thin(f.t_s, f.z_m[i]), color=cmap(i % 10), lw=1.0,
                label=f"{a.name} (+{a.offset_s * 1e3:.0f} ms)")
    ax.plot(*pd_.thin(f.t_s, f.z_d_m[0]), "k--", lw=1.0, label="setpoint $z_d$")
    ax.set_ylabel("depth z [m] (down)")
    ax.invert_yaxis()
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper right")
    ax.set_title(f"{f.name}: {len(f.agents)} agents, aligned by {f.aligned_by}")
    ax2.plot(*pd_.thin(f.t_s, f.spread_m * 100), color="tab:gray", lw=1.0, label="max − min")
    ax2.plot(*pd_.thin(f.t_s, f.std_m * 100), color="tab:blue", lw=1.0, label="std")
    ax2.axvspan(f.common_from_s, f.common_to_s, color="tab:green", alpha=0.06)
    ax2.set_ylabel("spread [cm]")
    ax2.set_xlabel("time since the first agent's dive start [s]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=7, loc="upper right")
    return png(fig)


def all_figures(report: Report) -> list[tuple[str, str, bytes]]:
    """(id, caption, png) in report order."""
    out = []
    for exp in pd_.experiments(report):
        cap = {"hold": "Depth holding at a fixed setpoint (cf. paper Fig. 5)",
               "sine": "Tracking a sinusoidal depth profile (cf. paper Fig. 6)"}.get(
            pd_.paper_experiment(exp), "Depth and setpoint")
        out.append((f"depth-{exp}", f"{exp}: {cap}; below, the steady state (last 20 s)",
                    depth_figure(report, exp)))
        out.append((f"phase-{exp}", f"{exp}: phase portraits of the tracking error "
                    "(cf. paper Figs. 7–8), ⊙ the desired state; below, the steady-state set",
                    phase_figure(report, exp)))
        spec = spectrum_figure(report, exp)
        if spec is not None:
            out.append((f"spectrum-{exp}", f"{exp}: one-sided amplitude spectrum of d̂ "
                        "(cf. paper Fig. 9)", spec))
    orbit = orbit_figure(report)
    if orbit is not None:
        out.append(("orbit", f"Orbits on waves from the simulator's truth, last "
                    f"{pd_.ORBIT_S:g} s (cf. paper Figs. 10–11)", orbit))
    out.append(("energy", "Motor energy of eq. (22) per trial, median per experiment and "
                "controller (log axis)", energy_figure(report)))
    for f in report.fleets:
        out.append((f"fleet-{f.name}", f"Fleet {f.name}: the agents' depths side by side "
                    "and their spread (shaded: every agent logging)", fleet_figure(f)))
    return out
