"""``report.rrd``: one Rerun recording of every trial, with a default blueprint.

Trials are **entities of one recording**, not separate recordings: they then share the
``dive_time`` timeline (seconds since each dive's start), overlay in the same plot and
need one blueprint; separate recordings would have to be switched between in the
viewer and could not be compared in one view. Entity layout (quantity before trial,
so a view's ``origin`` picks a quantity for every trial at once)::

    /{experiment}/depth/{controller}/{trial}/z_m      Scalars over dive_time (send_columns)
    /{experiment}/depth/{controller}/{trial}/z_d_m    Scalars (setpoint)
    /{experiment}/error/{controller}/{trial}          Scalars z̃ [m]
    /{experiment}/membrane/{controller}/{trial}       Scalars γ (gear angle) [deg]
    /{experiment}/dhat/{controller}/{trial}           Scalars d̂ [N/s] (if any)
    /{experiment}/phase/{controller}/{trial}          LineStrips2D (z̃, ż̃), static
    /{experiment}/phase/{controller}/origin           Points2D (0, 0), label "⊙", static
    /{experiment}/spectrum/{controller}/{trial}       BarChart |d̂|(f), abscissa in Hz, static
    /report/metrics  /report/energy                   TextDocument (markdown), static

Long series go through ``send_columns`` (one call per series), never ``log`` per sample.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from analysis.atomic import commit_temp, temp_name
from analysis.errors import OutputError
from analysis.pipeline import Report, TrialResult
from analysis.tables import energy_markdown, metrics_markdown

APP_ID = "ada_ground_report"
TIMELINE = "dive_time"
CONTROLLER_COLORS = {"AFFL": (31, 119, 180), "FL": (214, 39, 40)}
OTHER_COLORS = ((44, 160, 44), (148, 103, 189), (140, 86, 75), (23, 190, 207))
MAX_PHASE_POINTS = 20_000


def _color(controller: str, shade: int = 0) -> tuple[int, int, int, int]:
    r, g, b = CONTROLLER_COLORS.get(controller, OTHER_COLORS[hash(controller) % 4])
    k = 1.0 - 0.15 * (shade % 4)
    return (int(r * k), int(g * k), int(b * k), 255)


def path(r: TrialResult, quantity: str) -> str:
    """Entity path of one trial's ``quantity`` (see module doc)."""
    t = r.trial
    return f"/{_safe(t.experiment)}/{quantity}/{_safe(t.controller)}/{_safe(t.name)}"


def _safe(part: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in part) or "_"


def send_series(rec: rr.RecordingStream, entity: str, t_s: np.ndarray, values: np.ndarray,
                name: str, color: tuple[int, int, int, int], width: float = 1.5) -> None:
    """One time series as one ``send_columns`` call, with its static line style."""
    rec.log(entity, rr.SeriesLines(colors=[color], names=[name], widths=[width]), static=True)
    rec.send_columns(entity, indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(t_s, float))],
                     columns=rr.Scalars.columns(scalars=np.asarray(values, float)))


def _trial(rec: rr.RecordingStream, r: TrialResult, shade: int) -> None:
    t, c, te = r.trial, _color(r.trial.controller, shade), r.error
    label = f"{t.controller} {t.name}"
    send_series(rec, path(r, "depth") + "/z_m", te.t_s, te.z_m, f"z {label}", c)
    send_series(rec, path(r, "depth") + "/z_d_m", te.t_s, te.z_d_m, f"z_d {label}",
                (90, 90, 90, 255), 1.0)
    send_series(rec, path(r, "error"), te.t_s, te.e_m, f"z̃ {label}", c)
    tg, g = t.gamma()
    send_series(rec, path(r, "membrane"), tg, g, f"γ {label}", c)
    if r.dhat is not None:
        send_series(rec, path(r, "dhat"), r.dhat.t_s, r.dhat.d_hat_n_s, f"d̂ {label}", c)
    step = max(1, te.e_m.size // MAX_PHASE_POINTS)
    strip = np.column_stack([te.e_m[::step], te.edot_m_s[::step]])
    rec.log(path(r, "phase"), rr.LineStrips2D([strip], colors=[c], labels=[label],
                                              show_labels=False, radii=[0.0004]), static=True)
    if r.spectrum is not None:
        s = r.spectrum
        rec.log(path(r, "spectrum"), rr.BarChart(s.amplitude, abscissa=s.freq_hz, color=c,
                                                 widths=[s.df_hz] * s.freq_hz.size),
                static=True)


def blueprint(report: Report) -> rrb.Blueprint:
    """Default layout: a tab per experiment (depth, error, membrane, phase, spectra) + text."""
    tabs = []
    for exp in sorted({r.trial.experiment for r in report.results}):
        e = f"/{_safe(exp)}"
        t_end = max(float(r.error.t_s[-1]) for r in report.results if r.trial.experiment == exp)
        axis = rrb.TimeAxis(view_range=rrb.TimeRange(  # the whole dive, not ±20 s of cursor
            start=rrb.TimeRangeBoundary.absolute(seconds=0.0),
            end=rrb.TimeRangeBoundary.absolute(seconds=t_end)))
        ctrls = sorted({r.trial.controller for r in report.results if r.trial.experiment == exp})
        phase = [rrb.Spatial2DView(origin=f"{e}/phase/{_safe(c)}", name=f"phase z̃–ż̃ {c}")
                 for c in ctrls]
        spectra = [rrb.BarChartView(origin=f"{e}/spectrum/{_safe(c)}", name=f"|d̂| spectrum {c}")
                   for c in ctrls]
        tabs.append(rrb.Vertical(
            rrb.TimeSeriesView(origin=f"{e}/depth", name=f"{exp}: depth and setpoint [m]",
                               axis_x=axis),
            rrb.Horizontal(rrb.TimeSeriesView(origin=f"{e}/error", name="tracking error z̃ [m]",
                                              axis_x=axis),
                           rrb.TimeSeriesView(origin=f"{e}/membrane", axis_x=axis,
                                              name="membrane (gear) angle γ [deg]"),
                           rrb.TimeSeriesView(origin=f"{e}/dhat", name="d̂ [N/s]",
                                              axis_x=axis)),
            rrb.Horizontal(*phase, *spectra),
            row_shares=[3, 2, 3], name=exp))
    tabs.append(rrb.Horizontal(rrb.TextDocumentView(origin="/report/metrics", name="metrics"),
                               rrb.TextDocumentView(origin="/report/energy", name="energy"),
                               name="metrics & energy"))
    return rrb.Blueprint(rrb.Tabs(*tabs), collapse_panels=False)


def write_recording(report: Report, out: str | Path) -> Path:
    """Write ``report.rrd`` atomically (temp name, then rename) and return its path."""
    out = Path(out)
    tmp = temp_name(out)
    rec = rr.RecordingStream(APP_ID, recording_id=f"report-{out.parent.name or 'out'}")
    try:
        rec.save(tmp, default_blueprint=blueprint(report))
        shade: dict[str, int] = {}
        for r in report.results:
            k = f"{r.trial.experiment}/{r.trial.controller}"
            shade[k] = shade.get(k, -1) + 1
            _trial(rec, r, shade[k])
        for exp, ctrl in sorted({(r.trial.experiment, r.trial.controller)
                                 for r in report.results}):
            rec.log(f"/{_safe(exp)}/phase/{_safe(ctrl)}/origin",
                    rr.Points2D([[0.0, 0.0]], radii=[0.002], labels=["⊙ origin"],
                                colors=[(0, 0, 0, 255)]), static=True)
        rec.log("/report/metrics", rr.TextDocument(metrics_markdown(report),
                                                   media_type=rr.MediaType.MARKDOWN), static=True)
        rec.log("/report/energy", rr.TextDocument(energy_markdown(report),
                                                  media_type=rr.MediaType.MARKDOWN), static=True)
        rec.flush()
        rec.disconnect()
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(out, f"cannot write recording: {exc}") from None
    return commit_temp(tmp, out)


def fmt(x: float) -> str:
    """Short number for text panels."""
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.4g}"
