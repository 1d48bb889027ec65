"""``report.rrd``: one Rerun recording of every trial, with a default blueprint.

Trials are **entities of one recording**, not separate recordings: they share the
``dive_time`` timeline (seconds since each dive's start) and one blueprint. Two kinds of
entities (docs/analysis.md lists them all):

* the **data** — every trial's series over ``dive_time`` (``send_columns``), quantity
  before trial so one query selects a quantity for every trial::

      /{experiment}/depth/{controller}/{trial}/z_m    Scalars [m] (z_d_m beside it)
      /{experiment}/error/{controller}/{trial}        Scalars z̃ [m]
      /{experiment}/membrane/{controller}/{trial}     Scalars γ, gear angle [deg]
      /{experiment}/dhat/{controller}/{trial}         Scalars d̂ [N/s] (when there is one)
      /{experiment}/band/{quantity}/{controller}/{p05,median,p95}   campaigns (> 12 trials)

* the **figures** — static 2D geometry under ``/fig/...`` drawn by ``rerun_panels``,
  ``rerun_phase`` and ``rerun_spectra`` (axes, ticks and labels with units), and the
  metrics as markdown.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from analysis import plotdata as pd_
from analysis.atomic import commit_temp, temp_name
from analysis.errors import OutputError
from analysis.pipeline import Report, TrialResult
from analysis.rerun_blueprint import TIMELINE, blueprint, tabs
from analysis.rerun_panels import Panel, Tab, TextPanel, safe

APP_ID = "ada_ground_report"
SERIES = {  # quantity -> (name prefix with unit)
    "z_m": "z [m]", "z_d_m": "z_d [m]", "error": "z̃ [m]", "membrane": "γ [deg]",
    "dhat": "d_hat [N/s]"}


def path(r: TrialResult, quantity: str) -> str:
    """Entity path of one trial's ``quantity`` (see module doc)."""
    t = r.trial
    return f"/{safe(t.experiment)}/{quantity}/{safe(t.controller)}/{safe(t.name)}"


def send_series(rec: rr.RecordingStream, entity: str, t_s: np.ndarray, values: np.ndarray,
                name: str, color: tuple[int, int, int, int], width: float = 1.5,
                visible: bool = True) -> None:
    """One time series as one ``send_columns`` call, with its static line style."""
    rec.log(entity, rr.SeriesLines(colors=[color], names=[name], widths=[width],
                                   visible_series=[visible]), static=True)
    rec.send_columns(entity, indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(t_s, float))],
                     columns=rr.Scalars.columns(scalars=np.asarray(values, float)))


def _series(r: TrialResult) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    te = r.error
    out = {"depth": (te.t_s, te.z_m), "error": (te.t_s, te.e_m),
           "membrane": r.trial.gamma()}
    if r.dhat is not None:
        out["dhat"] = (r.dhat.t_s, r.dhat.d_hat_n_s)
    return out


def _trials(rec: rr.RecordingStream, report: Report) -> None:
    for exp in pd_.experiments(report):
        groups = pd_.groups(report, exp)
        for ctrl, rs in groups.items():
            cols = pd_.trial_rgbs(ctrl, len(rs), list(groups))
            for i, (r, rgb) in enumerate(zip(rs, cols, strict=True)):
                c, label = pd_.rgba8(rgb), f"{ctrl} {r.trial.name}"
                te = r.error
                for q, (t, v) in _series(r).items():
                    entity = path(r, q) + ("/z_m" if q == "depth" else "")
                    send_series(rec, entity, t, v, f"{SERIES['z_m' if q == 'depth' else q]} "
                                f"{label}", c)
                send_series(rec, path(r, "depth") + "/z_d_m", te.t_s, te.z_d_m,
                            f"{SERIES['z_d_m']} {label}", pd_.rgba8(pd_.SETPOINT_RGB), 1.0,
                            visible=i == 0)  # one setpoint line per group is enough
            if pd_.as_band(len(rs)):
                _bands(rec, exp, ctrl, rs, pd_.rgba8(pd_.base_rgb(ctrl, list(groups))))


def _bands(rec: rr.RecordingStream, exp: str, ctrl: str, rs: list[TrialResult],
           c: tuple[int, int, int, int]) -> None:
    """5 %, median and 95 % of each quantity over the group, as three series."""
    for q in ("depth", "error", "membrane", "dhat"):
        curves = [s[q] for r in rs if q in (s := _series(r))]
        if not curves:
            continue
        b = pd_.band([t for t, _ in curves], [v for _, v in curves])
        base = f"/{safe(exp)}/band/{q}/{safe(ctrl)}"
        unit = SERIES["z_m" if q == "depth" else q]
        for key, v, w in (("p05", b.low, 0.8), ("median", b.median, 2.0), ("p95", b.high, 0.8)):
            send_series(rec, f"{base}/{key}", b.t_s, v, f"{unit} {ctrl} {key} of {b.n}", c, w)


def _figures(rec: rr.RecordingStream, figure_tabs: list[Tab]) -> None:
    for tab in figure_tabs:
        for row in tab.rows:
            for _, p in row.panels:
                if isinstance(p, TextPanel):
                    rec.log(p.origin, rr.TextDocument(p.markdown,
                                                      media_type=rr.MediaType.MARKDOWN),
                            static=True)
                    continue
                assert isinstance(p, Panel)
                for rel, arch in p.entities:
                    rec.log(f"{p.origin}/{rel}", arch, static=True)


def write_recording(report: Report, out: str | Path, active_tab: int = 0) -> Path:
    """Write ``report.rrd`` atomically (temp name, then rename) and return its path."""
    out = Path(out)
    tmp = temp_name(out)
    rec = rr.RecordingStream(APP_ID, recording_id=f"report-{out.parent.name or 'out'}")
    figure_tabs = tabs(report)
    try:
        rec.save(tmp, default_blueprint=blueprint(report, active_tab, figure_tabs))
        _trials(rec, report)
        _figures(rec, figure_tabs)
        rec.flush()
        rec.disconnect()
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(out, f"cannot write recording: {exc}") from None
    return commit_temp(tmp, out)

