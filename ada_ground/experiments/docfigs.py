"""The figures of docs/validation.md and docs/analysis.md (matplotlib, Agg, PNG under docs/img/).

Pure renderers over the experiments' results; :mod:`ada_ground.experiments.validate`
decides what goes where. Every figure states its units and where its numbers come from.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.colors import LogNorm, TwoSlopeNorm  # noqa: E402

from ada_ground.experiments.loopstudy import CaseResult, SweepPoint, linear_psd  # noqa: E402

DPI = 100
CASE_COLORS = {("paper", "fl"): "tab:red", ("paper", "affl"): "tab:blue",
               ("ada-affl-2017", "fl"): "tab:orange", ("ada-affl-2017", "affl"): "tab:cyan"}


def png(fig: plt.Figure) -> bytes:
    """PNG bytes of a figure (closed afterwards); no timestamp, so reruns are equal."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def _rows(frame: pd.DataFrame) -> list[tuple[str, str]]:
    return list(dict.fromkeys(zip(frame["personality"], frame["plan"], strict=True)))


def _grid_axes(ax: plt.Axes, phis: Sequence[float], scales: Sequence[float], title: str,
               bottom: bool, left: bool) -> None:
    """φ across, noise down, labelled on the outer panels."""
    ax.set_xticks(range(len(phis)), [f"{p:g}" for p in phis], fontsize=7)
    ax.set_yticks(range(len(scales)), [f"{s:g}×" for s in scales], fontsize=7)
    ax.set_title(title, fontsize=8)
    if bottom:
        ax.set_xlabel("φ = CTRL_PHI [kg/s²]", fontsize=8)
    if left:
        ax.set_ylabel("sensor noise × datasheet", fontsize=8)


def heatmaps(frame: pd.DataFrame, panels: Sequence[tuple[str, str]], title: str,
             fmt: str = "{:.2f}", norm: str = "linear", vcenter: float = 1.0,
             cmap: str = "viridis") -> bytes:
    """One heatmap per (personality, plan) row and per panel column (metric column name,
    column title), φ across, noise down, every cell annotated."""
    rows = _rows(frame)
    rates = sorted(frame["step_rate"].unique())
    cols = [(rate, col, name) for rate in rates for col, name in panels]
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.3 * len(cols), 2.6 * len(rows)),
                             squeeze=False, layout="constrained")
    phis = sorted(frame["phi"].unique())
    scales = sorted(frame["noise_scale"].unique())
    for i, (pers, plan) in enumerate(rows):
        for j, (rate, col, name) in enumerate(cols):
            ax = axes[i][j]
            sub = frame[(frame["personality"] == pers) & (frame["plan"] == plan)
                        & (frame["step_rate"] == rate)]
            grid = sub.pivot_table(index="noise_scale", columns="phi", values=col,
                                   aggfunc="first").reindex(index=scales, columns=phis)
            z = grid.to_numpy(dtype=float)
            finite = z[np.isfinite(z)]
            kw: dict[str, object] = {"cmap": cmap}
            if norm == "log" and finite.size and np.all(finite > 0):
                lo, hi = float(finite.min()), float(finite.max())
                kw["norm"] = LogNorm(vmin=min(lo, vcenter * 0.99), vmax=max(hi, vcenter * 1.01))
            elif norm == "center" and finite.size:
                lo, hi = float(finite.min()), float(finite.max())
                kw["norm"] = TwoSlopeNorm(vcenter=vcenter, vmin=min(lo, vcenter - 1e-9),
                                          vmax=max(hi, vcenter + 1e-9))
            im = ax.imshow(z, origin="lower", aspect="auto", **kw)
            for (a, b), v in np.ndenumerate(z):
                r, g, bl, _ = im.cmap(im.norm(v)) if math.isfinite(v) else (1, 1, 1, 1)
                light = 0.299 * r + 0.587 * g + 0.114 * bl > 0.55
                ax.text(b, a, "–" if not math.isfinite(v) else fmt.format(v), ha="center",
                        va="center", fontsize=7, color="k" if light else "white")
            _grid_axes(ax, phis, scales, f"{pers}, {plan}\n{name}, {rate:g} steps/s",
                       i == len(rows) - 1, j == 0)
    fig.suptitle(title, fontsize=10)
    return png(fig)


def observations_map(frame: pd.DataFrame) -> bytes:
    """Where each of the paper's observations holds: M (0.4 Hz mode), E (energy parity),
    A (AFFL better); green where all three hold together."""
    rows = _rows(frame)
    rates = sorted(frame["step_rate"].unique())
    phis = sorted(frame["phi"].unique())
    scales = sorted(frame["noise_scale"].unique())
    fig, axes = plt.subplots(len(rows), len(rates), figsize=(4.2 * len(rates), 2.6 * len(rows)),
                             squeeze=False, layout="constrained")
    for i, (pers, plan) in enumerate(rows):
        for j, rate in enumerate(rates):
            ax = axes[i][j]
            sub = frame[(frame["personality"] == pers) & (frame["plan"] == plan)
                        & (frame["step_rate"] == rate)].set_index(["noise_scale", "phi"])
            img = np.zeros((len(scales), len(phis)))
            for a, s in enumerate(scales):
                for b, p in enumerate(phis):
                    r = sub.loc[(s, p)]
                    img[a, b] = 2 if r["all_three"] else (
                        1 if r["mode_04"] + r["parity"] + r["affl_better"] >= 2 else 0)
                    txt = "".join(k for k, on in (("M", r["mode_04"]), ("E", r["parity"]),
                                                  ("A", r["affl_better"])) if on) or "·"
                    ax.text(b, a, txt, ha="center", va="center", fontsize=8)
            ax.imshow(img, origin="lower", aspect="auto", cmap="Greens", vmin=0, vmax=2.5)
            _grid_axes(ax, phis, scales, f"{pers}, {plan}, {rate:g} steps/s",
                       i == len(rows) - 1, j == 0)
    fig.suptitle("Where the paper's observations hold: M = d̂ mode 0.3–0.5 Hz (significant),\n"
                 "E = Ē_AFFL/Ē_FL in 0.9–1.1 (2 Hz), A = AFFL RMS ≤ 0.8 × FL; "
                 "dark green: all three", fontsize=9)
    return png(fig)


def pole_sweeps(cases: Sequence[CaseResult], sweeps: dict[str, dict[tuple[str, str],
                                                                   list[SweepPoint]]]) -> bytes:
    """Frequency and damping of the oscillatory poles below 2 Hz of the linear loop (rate
    limit ignored) as λ, ρ, τ and φ vary: the least damped pair as a line, the others as
    dots; one colour per case, FL round, AFFL crosses."""
    from matplotlib.ticker import NullFormatter

    names = list(sweeps)
    fig, axes = plt.subplots(2, len(names), figsize=(3.7 * len(names), 6.0), squeeze=False,
                             layout="constrained")
    for j, name in enumerate(names):
        for key, pts in sweeps[name].items():
            c = CASE_COLORS.get(key, "k")
            mk = "x" if key[1] == "affl" else "o"
            vals = sorted({p.value for p in pts})
            least = [min((p for p in pts if p.value == v), key=lambda p: p.damping)
                     for v in vals]
            axes[0][j].plot(vals, [p.freq_hz for p in least], mk + "-", color=c, ms=4, lw=1.2,
                            label=f"{key[0]} {key[1].upper()}")
            axes[1][j].plot(vals, [p.damping for p in least], mk + "-", color=c, ms=4, lw=1.2)
            rest = [p for p in pts if p not in least]
            axes[0][j].scatter([p.value for p in rest], [p.freq_hz for p in rest], color=c,
                               s=8, alpha=0.35, marker=mk)
            axes[1][j].scatter([p.value for p in rest], [p.damping for p in rest], color=c,
                               s=8, alpha=0.35, marker=mk)
        axes[1][j].axhline(0, color="k", lw=0.8)
        axes[1][j].set_xlabel(name, fontsize=9)
        base = next(iter(cases)).params.get(name) if cases else None
        vals = sorted({p.value for pts in sweeps[name].values() for p in pts})
        for ax in (axes[0][j], axes[1][j]):
            ax.set_xscale("log")
            ax.set_xticks(vals, [f"{v:g}" for v in vals], fontsize=7, rotation=45)
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.grid(alpha=0.3)
            if base:
                ax.axvline(base, color="0.5", ls=":", lw=1)
    axes[0][0].set_ylabel("pole pair f [Hz]")
    axes[1][0].set_ylabel("damping ζ (< 0: unstable)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Linearised loop with the observer, rate limit ignored: the least damped "
                 "pair below 2 Hz (line) and the other pairs (dots); dotted: shipped value",
                 fontsize=10)
    return png(fig)


def spectra_overlay(cases: Sequence[CaseResult]) -> bytes:
    """Per case: simulated Welch PSD of z̃ and γ (95 % band) and the linear loop's
    noise-driven prediction at the describing-function gain, pole frequencies marked."""
    fig, axes = plt.subplots(len(cases), 2, figsize=(11, 2.7 * len(cases)), squeeze=False,
                             layout="constrained")
    for i, c in enumerate(cases):
        for j, (w, out, unit) in enumerate(((c.depth, "z_m", "m²/Hz"),
                                            (c.gamma, "gamma", "deg²/Hz"))):
            ax = axes[i][j]
            keep = (w.freq_hz > 0) & (w.freq_hz <= 5.0)
            f = w.freq_hz[keep]
            to_psd = 1.0 / (2.0 * w.enbw_hz)  # amplitude = √(2·PSD·ENBW)
            ax.fill_between(f, w.lower[keep] ** 2 * to_psd, w.upper[keep] ** 2 * to_psd,
                            color="0.8", label="simulated, 95 % interval")
            ax.plot(f, w.psd[keep], color=CASE_COLORS[(c.personality, c.controller)], lw=1.2,
                    label=f"simulated ({w.records} dives, ν = {w.dof:.0f})")
            fl = np.linspace(f[0], f[-1], 400)
            ax.plot(fl, linear_psd(c, fl, out), "k--", lw=1,
                    label=f"linear loop, N = {c.ridf_gain:.2f}")
            for p in c.poles:
                if 0.02 < p.freq_hz < 5.0 and p.damping < 0.7:
                    ax.axvline(p.freq_hz, color="tab:purple", lw=0.8, ls=":")
            ax.set_yscale("log")
            ax.set_xscale("log")
            ax.set_xlim(f[0], 5.0)
            ax.grid(alpha=0.3, which="both")
            ax.set_title(f"{c.personality} {c.controller.upper()} ({c.plan}): "
                         f"{'depth error z̃' if j == 0 else 'gear angle γ'}", fontsize=9)
            ax.set_ylabel(f"PSD [{unit}]", fontsize=8)
            if i == 0:
                ax.legend(fontsize=7, loc="lower left")
    for ax in axes[-1]:
        ax.set_xlabel("frequency [Hz] (dotted: poles with ζ < 0.7)")
    return png(fig)


def start_comparison(traces: dict[str, list[tuple[np.ndarray, np.ndarray]]],
                     setpoints: dict[str, tuple[np.ndarray, np.ndarray]]) -> bytes:
    """Fig. 5 from two starts: the firmware's depth over time per (start, controller)."""
    keys = list(traces)
    fig, axes = plt.subplots(1, len(keys), figsize=(3.6 * len(keys), 3.4), sharey=True,
                             squeeze=False, layout="constrained")
    for ax, key in zip(axes[0], keys, strict=True):
        for t, z in traces[key]:
            ax.plot(t, z, lw=1, color="tab:blue" if "AFFL" in key else "tab:red", alpha=0.8)
        ts, zs = setpoints[key]
        ax.plot(ts, zs, "k--", lw=1)
        ax.set_title(key, fontsize=9)
        ax.set_xlabel("t since the dive start [s]")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("depth below the p0 point [m]")
    axes[0][0].invert_yaxis()
    return png(fig)


def aliasing_figure(f40: np.ndarray, a40: np.ndarray, f2: np.ndarray, a2: np.ndarray,
                    known_hz: float) -> bytes:
    """d̂'s amplitude spectrum from the 40 Hz replay and from the 2 Hz records."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.0), layout="constrained")
    axes[0].vlines(f40, 0, a40, color="tab:blue")
    axes[0].set_xlim(0, 5)
    axes[0].axvline(known_hz, color="tab:orange", ls=":",
                    label=f"strongest line above 1 Hz: {known_hz:.2f} Hz")
    axes[0].set_title("d̂ from the 40 Hz replay (exact), hold-2017 AFFL, t ≥ 10 s", fontsize=9)
    axes[1].vlines(f2, 0, a2, color="tab:red")
    axes[1].set_xlim(0, 1)
    axes[1].axvline(abs(2.0 - known_hz), color="tab:orange", ls=":",
                    label=f"|2 − {known_hz:.2f}| Hz: where {known_hz:.2f} Hz folds")
    axes[1].set_title("the same d̂ every 20th loop (2 Hz records): aliased", fontsize=9)
    for ax in axes:
        ax.set_xlabel("frequency [Hz]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("amplitude [N/s]")
    return png(fig)
