"""The report's default blueprint: one tab per question of the paper.

Per experiment: **tracking** (depth and setpoint, the steady state below), **phase**
(portraits and the steady-state set), **d_hat spectra**, and for waves dives with truth the
**orbit**; then **energy**, **metrics** and **signals** (the time series, interactive).
Side panels start collapsed so the plots have the window. Adding a tab is adding a
function that returns a :class:`~analysis.rerun_panels.Tab` to :func:`tabs`.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from analysis import plotdata as pd_
from analysis.pipeline import Report
from analysis.rerun_panels import (
    FIG,
    Panel,
    Row,
    Tab,
    TextPanel,
    orbit_tab,
    safe,
    tracking_tab,
)
from analysis.rerun_phase import phase_tab
from analysis.rerun_spectra import energy_tab, spectra_tab
from analysis.tables import metrics_markdown

TIMELINE = "dive_time"
BACKGROUND = (18, 18, 20, 255)
SIGNALS = (  # quantity (entity path part), view name
    ("depth", "depth z and setpoint z_d [m]"), ("error", "tracking error z̃ [m]"),
    ("membrane", "membrane (gear) angle γ [deg]"), ("dhat", "d_hat [N/s]"))


def metrics_tab(report: Report) -> Tab:
    """The metrics tables as one markdown document."""
    return Tab("metrics", [Row(1.0, [(1.0, TextPanel(f"{FIG}/metrics", "metrics",
                                                     metrics_markdown(report)))])])


def tabs(report: Report) -> list[Tab]:
    """Every figure tab of the report, in order (the signals tab is added by
    :func:`blueprint`)."""
    out: list[Tab] = []
    for exp in pd_.experiments(report):
        g = pd_.groups(report, exp)
        out += [tracking_tab(exp, g), phase_tab(exp, g)]
        out += [t for t in (spectra_tab(exp, g), orbit_tab(exp, g)) if t is not None]
    return out + [energy_tab(report), metrics_tab(report)]


def view(p: Panel | TextPanel) -> rrb.View:
    """The view showing one panel."""
    if isinstance(p, TextPanel):
        return rrb.TextDocumentView(origin=p.origin, name=p.name)
    (x0, x1), (y0, y1) = p.bounds
    return rrb.Spatial2DView(origin=p.origin, name=p.name, background=BACKGROUND,
                             visual_bounds=rrb.VisualBounds2D(x_range=(x0, x1),
                                                              y_range=(y0, y1)))


def container(tab: Tab) -> rrb.Container:
    """A tab's rows as a Vertical of Horizontals."""
    rows = [rrb.Horizontal(*(view(p) for _, p in row.panels),
                           column_shares=[s for s, _ in row.panels]) for row in tab.rows]
    return rrb.Vertical(*rows, row_shares=[r.share for r in tab.rows], name=tab.name)


def signal_contents(report: Report, quantity: str) -> list[str]:
    """Entity queries of one quantity: each trial's series for small groups, the band
    series (5 %, median, 95 %) for campaigns."""
    out = []
    for exp in pd_.experiments(report):
        for ctrl, rs in pd_.groups(report, exp).items():
            e, c = safe(exp), safe(ctrl)
            if not pd_.as_band(len(rs)):
                out.append(f"/{e}/{quantity}/{c}/**")
                continue
            out.append(f"/{e}/band/{quantity}/{c}/**")
            if quantity == "depth":  # and the group's setpoint once
                out.append(f"/{e}/depth/{c}/{safe(rs[0].trial.name)}/z_d_m")
    return out


def signals_tab(report: Report) -> rrb.Container:
    """The time series themselves (hover shows values); the time axis is the viewer's."""
    t_end = max(float(r.error.t_s[-1]) for r in report.results)
    axis = rrb.TimeAxis(view_range=rrb.TimeRange(
        start=rrb.TimeRangeBoundary.absolute(seconds=0.0),
        end=rrb.TimeRangeBoundary.absolute(seconds=t_end)))
    many = sum(1 for _ in signal_contents(report, "error")) > 4 or len(report.results) > 8
    views = [rrb.TimeSeriesView(origin="/", contents=signal_contents(report, q), name=name,
                                axis_x=axis, plot_legend=rrb.PlotLegend(
                                    corner=rrb.Corner2D.RightTop, visible=not many))
             for q, name in SIGNALS]
    return rrb.Grid(*views, grid_columns=2, name="signals")


def blueprint(report: Report, active_tab: int = 0,
              figure_tabs: list[Tab] | None = None) -> rrb.Blueprint:
    """The default layout (``active_tab`` selects the tab shown first)."""
    ts = figure_tabs if figure_tabs is not None else tabs(report)
    root = rrb.Tabs(*(container(t) for t in ts), signals_tab(report), active_tab=active_tab)
    return rrb.Blueprint(root, rrb.TimePanel(state="collapsed", timeline=TIMELINE),
                         collapse_panels=True)
