"""Phase-portrait panels (paper Figs. 7–8): z̃ right, ż̃ up, the origin ⊙ and the sets of
eqs. (19)–(20), and below them a zoom on the steady-state set (in mm and mm/s)."""

from __future__ import annotations

import numpy as np

from analysis import plotdata as pd_
from analysis.pipeline import TrialResult
from analysis.rerun_axes import Axes, Entity, symmetric
from analysis.rerun_panels import FIG, Panel, Row, Tab, panel, safe, series_entities, slot_px

ORIGIN_RING = (255, 255, 255, 255)
BOUND_RGBA = (255, 214, 10, 255)  # our ε̂ set (eqs. 19–20)
PAPER_RGBA = (160, 160, 160, 255)  # the paper's bound
FIXED_RGBA = (255, 80, 200, 255)
START_RGBA = (120, 255, 120, 255)
Legend = list[tuple[str, tuple[int, int, int, int]]]


def _origin(ax: Axes) -> list[Entity]:
    """⊙: a white ring with a dark centre (visible on the dark background)."""
    return [("origin/ring", ax.points([0.0], [0.0], ORIGIN_RING, 13.0, order=30.0)),
            ("origin/dot", ax.points([0.0], [0.0], (20, 20, 20, 255), 5.0, order=31.0))]


def _mean_bound(rs: list[TrialResult]) -> float:
    return float(np.mean([r.bounds.bound_m_s3 for r in rs]))


def _sets(ax: Axes, ctrl: str, rs: list[TrialResult], scale: float, legend: Legend,
          paper: bool) -> list[Entity]:
    """The eq. 19–20 box of this group's ε̂ (or m⁻¹|d|) and, if asked, the paper's."""
    lam = pd_.lam(rs[0])
    eps = _mean_bound(rs)
    what = "ε" if ctrl == "AFFL" else "m⁻¹|d|"
    a, b = (scale * v for v in pd_.bound_box(eps, lam))
    out = [("bounds/ours", ax.box(-a, a, -b, b, BOUND_RGBA, f"eqs. 19–20 with {what}"))]
    legend.append((f"eqs. 19–20: {what} = {eps:.3g} m/s³", BOUND_RGBA))
    if paper and ctrl in pd_.PAPER_BOUND:
        pa, pb = (scale * v for v in pd_.bound_box(pd_.PAPER_BOUND[ctrl], lam))
        out.append(("bounds/paper", ax.box(-pa, pa, -pb, pb, PAPER_RGBA, "paper's bound")))
        legend.append((f"paper: {what} ≤ {pd_.PAPER_BOUND[ctrl]:g}", PAPER_RGBA))
    return out


def phase_tab(experiment: str, groups: dict[str, list[TrialResult]]) -> Tab:
    """Full portraits per controller on one scale, and the steady-state zoom below."""
    ctrls = list(groups)
    every = [r for rs in groups.values() for r in rs]
    shown = {c: rs[:pd_.SMALL_MULTIPLES_MAX] for c, rs in groups.items()}
    e_ext = max(float(np.max(np.abs(r.portrait.e_m))) for rs in shown.values() for r in rs)
    v_ext = max(float(np.max(np.abs(r.portrait.edot_m_s))) for rs in shown.values()
                for r in rs)
    zoom_e = max(max(float(np.max(np.abs(pd_.steady_part(r)[0]))) for r in every),
                 max(pd_.bound_box(_mean_bound(rs), pd_.lam(rs[0]))[0]
                     for rs in groups.values()))
    zoom_v = max(max(float(np.max(np.abs(pd_.steady_part(r)[1]))) for r in every),
                 max(pd_.bound_box(_mean_bound(rs), pd_.lam(rs[0]))[1]
                     for rs in groups.values()))
    col = 1.0 / len(ctrls)
    top, bottom = [], []
    for ctrl in ctrls:
        rs = groups[ctrl]
        n_txt = pd_.n_trials(len(rs), len(shown[ctrl]))
        ax = Axes(symmetric(e_ext), symmetric(v_ext), "tracking error z̃ [m]",
                  "error rate dz̃/dt [m/s], up", f"{ctrl} — phase portrait, {n_txt}",
                  slot_px(0.55, col), legend_rows=2, left_chars=6)
        legend: Legend = [("⊙ desired state", ORIGIN_RING)]
        data = [("axis0/h", ax.hline(0.0, (110, 110, 110, 255))),
                ("axis0/v", ax.vline(0.0, (110, 110, 110, 255)))]
        data += series_entities(ax, ctrl, shown[ctrl], ctrls,
                                lambda r: (r.portrait.e_m, r.portrait.edot_m_s), legend)
        starts = [(r.portrait.e_m[0], r.portrait.edot_m_s[0]) for r in shown[ctrl]]
        data.append(("start", ax.points([s[0] for s in starts], [s[1] for s in starts],
                                        START_RGBA, 6.0)))
        legend.append(("● start", START_RGBA))
        data += _sets(ax, ctrl, rs, 1.0, legend, paper=True)
        data += _fixed_points(ax, rs, 1.0, legend)
        data += _origin(ax)
        top.append((col, panel(f"{FIG}/{safe(experiment)}/phase/{safe(ctrl)}",
                               f"{experiment}: {ctrl} phase portrait z̃ [m], dz̃/dt [m/s]", ax,
                               data + ax.legend(legend))))
        bottom.append((col, _zoom(experiment, ctrl, rs, ctrls, zoom_e, zoom_v, col)))
    return Tab(f"{experiment} · phase", [Row(0.55, top), Row(0.45, bottom)])


def _fixed_points(ax: Axes, rs: list[TrialResult], scale: float, legend: Legend
                  ) -> list[Entity]:
    """× where each trial settles (mean of the last 20 s); all trials, even in campaigns."""
    fx = [scale * r.portrait.fixed_point_m for r in rs]
    fv = [scale * r.portrait.fixed_point_m_s for r in rs]
    legend.append(("● steady mean", FIXED_RGBA))
    return [("fixed_points", ax.points(fx, fv, FIXED_RGBA, 5.0, order=25.0))]


def _zoom(experiment: str, ctrl: str, rs: list[TrialResult], ctrls: list[str],
          e_ext: float, v_ext: float, col: float) -> Panel:
    ax = Axes(symmetric(1000 * e_ext, 0.15), symmetric(1000 * v_ext, 0.15), "z̃ [mm]",
              "dz̃/dt [mm/s], up", f"{ctrl} — steady-state set (after settling)",
              slot_px(0.45, col), legend_rows=1, left_chars=6)
    legend: Legend = []
    data = [("axis0/h", ax.hline(0.0, (110, 110, 110, 255))),
            ("axis0/v", ax.vline(0.0, (110, 110, 110, 255)))]

    def xy(r: TrialResult) -> tuple[np.ndarray, np.ndarray]:
        e, v = pd_.steady_part(r)
        return 1000 * e, 1000 * v

    data += series_entities(ax, ctrl, rs[:pd_.SMALL_MULTIPLES_MAX], ctrls, xy, legend)
    data += _sets(ax, ctrl, rs, 1000.0, legend, paper=False)
    data += _fixed_points(ax, rs, 1000.0, legend)
    data += _origin(ax)
    return panel(f"{FIG}/{safe(experiment)}/phase_zoom/{safe(ctrl)}",
                 f"{experiment}: {ctrl} steady-state set z̃ [mm], dz̃/dt [mm/s]", ax,
                 data + ax.legend(legend))
