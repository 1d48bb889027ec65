"""The report's tabs as data: which panels, where, and the entities each one draws.

A :class:`Tab` is rows of panels with shares; the blueprint (``rerun_blueprint``) turns
it into Rerun containers and views, the writer logs each :class:`Panel`'s entities under
its ``origin``. Panel sizes are planned for the viewer's default 1600×1000 window with
the side panels collapsed (``TAB_PX``), so every figure is readable without touching it.
This module holds the model and the tracking panels (paper Figs. 5–6) and the orbit
(Figs. 10–11); ``rerun_phase`` and ``rerun_spectra`` hold the others.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from analysis import plotdata as pd_
from analysis.pipeline import TrialResult
from analysis.rerun_axes import Axes, Entity, padded
from analysis.tables import fixed

TAB_PX = (1600.0, 890.0)  # a tab's content at the default window, side panels collapsed
VIEW_TITLE_PX = 24.0
FIG = "/fig"  # entity root of the figures
LEGEND_TRIALS_MAX = 6  # more trials than this share one legend entry


@dataclass(frozen=True, eq=False)
class Panel:
    """A figure in a Spatial2DView: its entities (relative to ``origin``) and framing."""

    origin: str
    name: str
    entities: list[Entity]
    bounds: tuple[tuple[float, float], tuple[float, float]]
    axes: Axes | None = None


@dataclass(frozen=True, eq=False)
class TextPanel:
    """A markdown document in a TextDocumentView."""

    origin: str
    name: str
    markdown: str


@dataclass(frozen=True, eq=False)
class Row:
    """Panels side by side, with their column shares."""

    share: float
    panels: list[tuple[float, Panel | TextPanel]] = field(default_factory=list)


@dataclass(frozen=True, eq=False)
class Tab:
    """One tab: rows of panels."""

    name: str
    rows: list[Row]


def slot_px(row_share: float, col_share: float) -> tuple[float, float]:
    """Pixel size of a view's content taking these fractions of a tab."""
    return (TAB_PX[0] * col_share - 4.0, TAB_PX[1] * row_share - VIEW_TITLE_PX - 4.0)


def safe(part: str) -> str:
    """An entity path part: letters, digits, - _ . (others become _)."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in part) or "_"


def panel(origin: str, name: str, axes: Axes, data: list[Entity]) -> Panel:
    """A panel of ``axes`` with its frame and the data entities."""
    return Panel(origin, name, axes.frame_entities() + data, axes.bounds(), axes)


def _trial_styles(ctrl: str, rs: Sequence[TrialResult], all_ctrls: Sequence[str]
                  ) -> list[tuple[TrialResult, tuple[int, int, int, int], str]]:
    names = pd_.short_names([r.trial.name for r in rs])
    cols = pd_.trial_rgbs(ctrl, len(rs), all_ctrls)
    return [(r, pd_.rgba8(c), n) for r, c, n in zip(rs, cols, names, strict=True)]


def series_entities(ax: Axes, ctrl: str, rs: Sequence[TrialResult], all_ctrls: Sequence[str],
                    xy_of, legend: list[tuple[str, tuple[int, int, int, int]]]
                    ) -> list[Entity]:
    """One line per trial (≤ SMALL_MULTIPLES_MAX) or median and 5–95 % band over all;
    ``xy_of(r) -> (x, y)`` gives a trial's curve. Appends the legend entries."""
    if not pd_.as_band(len(rs)):
        out = []
        styles = _trial_styles(ctrl, rs, all_ctrls)
        for r, rgba, short in styles:
            x, y = pd_.thin(*xy_of(r))
            out.append((f"trials/{safe(r.trial.name)}", ax.line(x, y, rgba, 1.6,
                                                                label=r.trial.name)))
            if len(styles) <= LEGEND_TRIALS_MAX:
                legend.append((short, rgba))
        if len(styles) > LEGEND_TRIALS_MAX:  # one entry, light to dark, for many trials
            legend.append((f"{len(styles)} trials {styles[0][2]} … {styles[-1][2]}",
                           pd_.rgba8(pd_.base_rgb(ctrl, all_ctrls))))
        return out
    curves = [xy_of(r) for r in rs]
    b = pd_.band([c[0] for c in curves], [c[1] for c in curves])
    base = pd_.base_rgb(ctrl, all_ctrls)
    legend += [(f"median of {b.n}", pd_.rgba8(base)), ("5–95 %", pd_.rgba8(base, 0.55))]
    return [("band", ax.band(b.t_s, b.low, b.high, pd_.rgba8(base, 0.28))),
            ("median", ax.line(b.t_s, b.median, pd_.rgba8(base), 2.0, label="median"))]


SETPOINT = pd_.rgba8(pd_.SETPOINT_RGB)


def tracking_tab(experiment: str, groups: dict[str, list[TrialResult]]) -> Tab:
    """Depth and setpoint per controller (depth down, dive seconds), and below it the
    steady state: z̃ over the last 20 s, on one scale for every controller."""
    ctrls = list(groups)
    every = [r for rs in groups.values() for r in rs]
    t_end = max(float(r.error.t_s[-1]) for r in every)
    z_all = np.concatenate([np.r_[r.error.z_m, r.error.z_d_m] for r in every])
    z_lim = padded(min(0.0, float(z_all.min())), float(z_all.max()), 0.04)
    t0, t1 = pd_.steady_window(every)
    tail = np.concatenate([r.error.e_m[r.error.t_s >= t0] for r in every]) * 1000.0
    e_lim = padded(min(float(tail.min()), 0.0), max(float(tail.max()), 0.0), 0.08, 0.5)
    top, bottom = [], []
    col = 1.0 / len(ctrls)
    for ctrl in ctrls:
        rs = groups[ctrl]
        legend: list[tuple[str, tuple[int, int, int, int]]] = [("setpoint z_d", SETPOINT)]
        ax = Axes((0.0, t_end), z_lim, "dive time t [s]", "depth z [m], down",
                  f"{ctrl} — depth and setpoint, {pd_.n_trials(len(rs))}", slot_px(0.6, col),
                  y_down=True, left_chars=5)
        zd = rs[0].error
        data = [("setpoint", ax.line(*pd_.thin(zd.t_s, zd.z_d_m), SETPOINT, 2.2, "z_d", 6.0))]
        data += series_entities(ax, ctrl, rs, ctrls, lambda r: (r.error.t_s, r.error.z_m),
                                legend)
        origin = f"{FIG}/{safe(experiment)}/tracking/{safe(ctrl)}"
        top.append((col, panel(origin, f"{experiment}: {ctrl} depth z [m] vs dive time [s]",
                               ax, data + ax.legend(legend))))
        bottom.append((col, _steady_panel(experiment, ctrl, rs, ctrls, (t0, t1), e_lim, col)))
    return Tab(f"{experiment} · tracking", [Row(0.6, top), Row(0.4, bottom)])


def _steady_panel(experiment: str, ctrl: str, rs: list[TrialResult], ctrls: list[str],
                  window: tuple[float, float], e_lim: tuple[float, float], col: float) -> Panel:
    t0, t1 = window
    mean_mm = 1000.0 * float(np.mean([r.metrics.steady_state_error_m for r in rs]))
    ax = Axes((t0, t1), e_lim, "dive time t [s]", "z̃ = z − z_d [mm], deeper down",
              f"{ctrl} — steady state: last {t1 - t0:.0f} s, mean z̃ = "
              f"{fixed(mean_mm, 2)} mm", slot_px(0.4, col), y_down=True, left_chars=6)
    legend: list[tuple[str, tuple[int, int, int, int]]] = [("z̃ = 0", SETPOINT)]

    def xy(r: TrialResult) -> tuple[np.ndarray, np.ndarray]:
        keep = r.error.t_s >= t0
        return r.error.t_s[keep], 1000.0 * r.error.e_m[keep]

    data = [("zero", ax.hline(0.0, SETPOINT, 1.6))]
    data += series_entities(ax, ctrl, rs, ctrls, xy, legend)
    origin = f"{FIG}/{safe(experiment)}/steady/{safe(ctrl)}"
    return panel(origin, f"{experiment}: {ctrl} steady-state error z̃ [mm]", ax,
                 data + ax.legend(legend))


def orbit_tab(experiment: str, groups: dict[str, list[TrialResult]]) -> Tab | None:
    """Orbits on waves from the truth: x − drift against true depth (down), one scale
    for both axes (paper Figs. 10–11); None without truth."""
    orbits = {c: [(r, o) for r in rs if (o := pd_.orbit(r)) is not None]
              for c, rs in groups.items()}
    orbits = {c: v for c, v in orbits.items() if v}
    if not orbits:
        return None
    xs = np.concatenate([o[0] for v in orbits.values() for _, o in v])
    zs = np.concatenate([o[1] for v in orbits.values() for _, o in v])
    col = 1.0 / len(orbits)
    px = slot_px(1.0, col)
    probe = Axes((0, 1), (0, 1), "", "", "", px, left_chars=5)
    # the same metres per pixel on x and y, both ranges inside the frame
    span = 1.3 * max(float(np.ptp(zs)), float(np.ptp(xs)) / probe.width, 1e-3)
    z_mid, x_mid = (0.5 * (float(v.min()) + float(v.max())) for v in (zs, xs))
    z_lim = (z_mid - span / 2, z_mid + span / 2)
    x_half = 0.5 * span * probe.width
    panels = []
    for ctrl, items in orbits.items():
        rs = [r for r, _ in items]
        ax = Axes((x_mid - x_half, x_mid + x_half), z_lim, "horizontal x − drift [m]",
                  "true depth [m], down", f"{ctrl} — orbit, last {pd_.ORBIT_S:g} s "
                  f"({pd_.n_trials(len(rs))})", px, y_down=True, left_chars=5)
        legend: list[tuple[str, tuple[int, int, int, int]]] = []
        data = series_entities(ax, ctrl, rs[:pd_.SMALL_MULTIPLES_MAX], list(orbits),
                               lambda r: pd_.orbit(r), legend)
        panels.append((col, panel(f"{FIG}/{safe(experiment)}/orbit/{safe(ctrl)}",
                                  f"{experiment}: {ctrl} orbit x–z [m]", ax,
                                  data + ax.legend(legend))))
    return Tab(f"{experiment} · orbit", [Row(1.0, panels)])
