"""Each kind of report's recording, read back with Rerun's own reader, against the views
table of docs/analysis.md: tabs, views, origins and axis labels (with units), panels
collapsed, markdown tables that render (column counts match), every trial's data."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import plotdata
from analysis.pipeline import analyse
from analysis.rerun_writer import write_recording
from analysis.synthetic import dive
from firmware_protocol.params import Profile
from tests._rrd import read

DOC = Path(__file__).resolve().parents[1] / "docs" / "analysis.md"
COLLAPSED = 2  # PanelState


def doc_views() -> list[dict[str, str]]:
    """The rows of the views table in docs/analysis.md."""
    text = DOC.read_text()
    body = text.split("<!-- views-table: read by tests/test_rerun_views.py -->", 1)[1]
    lines = [ln for ln in body.strip().splitlines()]
    rows = []
    for ln in lines[2:]:
        if not ln.startswith("|"):
            break
        cells = [c.strip().strip("`").replace("\\|", "|")
                 for c in re.split(r"(?<!\\)\|", ln.strip())[1:-1]]
        rows.append(dict(zip(("tab", "view", "class", "origin", "x", "y", "when"), cells,
                             strict=True)))
    assert len(rows) >= 10
    return rows


def _pattern(template: str) -> re.Pattern:
    """A documented name with {exp}/{ctrl} as a regex (a repeat must be the same)."""
    seen: set[str] = set()
    out = []
    for p in re.split(r"(\{exp\}|\{ctrl\})", template):
        if p in ("{exp}", "{ctrl}"):
            g = p[1:-1]
            out.append(f"(?P={g})" if g in seen else f"(?P<{g}>[^/:·]+?)")
            seen.add(g)
        else:
            out.append(re.escape(p))
    return re.compile("".join(out) + "$")


def _with_truth(t):
    n = len(t.samples_40hz)
    time_s = np.arange(n) / 40.0
    w = 2 * np.pi / 1.5
    truth = pd.DataFrame({"t_s": time_s, "x_m": 0.007 * time_s + 0.068 * np.sin(w * time_s),
                          "z_true_m": 0.25 + 0.06 * np.cos(w * time_s)})
    return dataclasses.replace(t, truth=truth)


def _renamed(t, experiment, personality):
    return dataclasses.replace(t, experiment=experiment, personality=personality)


REPORTS = {
    "sine-4": lambda: [dive(c, Profile.SINE, seed=i, name=f"sine-{c.lower()}-{i}")
                       for c in ("AFFL", "FL") for i in range(2)],
    "hold-personalities": lambda: [
        _renamed(dive(c, seed=i + 10 * k, name=f"{exp}-{c.lower()}-{i}"), exp, pers)
        for k, (exp, pers) in enumerate((("hold", "paper"), ("hold-2017", "ada-affl-2017")))
        for c in ("AFFL", "FL") for i in range(2)],
    "waves": lambda: [_with_truth(dive(c, Profile.ISOBAR, seed=i, name=f"waves-{c}-{i}"))
                      for c in ("AFFL", "FL") for i in range(2)],
    "campaign": lambda: [dive(c, seed=i, name=f"camp-{c.lower()}-{i:03d}")
                         for c in ("AFFL", "FL") for i in range(15)],
}


@pytest.fixture(scope="module", params=sorted(REPORTS))
def built(request, tmp_path_factory):
    report = analyse(REPORTS[request.param]())
    out = write_recording(report, tmp_path_factory.mktemp(request.param) / "report.rrd")
    return request.param, report, read(out)


def test_every_view_is_documented_with_its_axes_and_units(built):
    kind, report, rrd = built
    rows = doc_views()
    assert rrd.tabs and rrd.active_tab == rrd.tabs[0]
    for v in rrd.views:
        matches = [r for r in rows if _pattern(r["view"]).match(v.name)
                   and _pattern(r["origin"]).match(v.origin) and _pattern(r["tab"]).match(v.tab)]
        assert len(matches) == 1, (kind, v)
        row = matches[0]
        assert v.cls == row["class"], (v, row)
        for axis in ("x", "y"):
            if row[axis]:
                assert rrd.labels(f"{v.origin}/axes/{axis}_label") == [row[axis]], v
                if row[axis] != "experiment and controller":  # the one categorical axis
                    assert re.search(r"\[[^\]]+\]", row[axis]), row  # a unit
        if v.cls == "2D":
            assert rrd.labels(f"{v.origin}/axes/title"), v
            assert rrd.labels(f"{v.origin}/axes/x_ticks") and rrd.labels(
                f"{v.origin}/axes/y_ticks"), v


def test_the_tabs_answer_the_papers_questions_per_experiment(built):
    kind, report, rrd = built
    rows = doc_views()
    for exp in plotdata.experiments(report):
        groups = plotdata.groups(report, exp)
        for row in rows:
            if "{exp}" not in row["tab"]:
                continue
            ctrls = list(groups) if "{ctrl}" in row["view"] else [None]
            for ctrl in ctrls:
                want = {"always": True,
                        "d̂ ≠ 0": ctrl is not None and any(plotdata.spectrum_curve(r)
                                                          for r in groups[ctrl]),
                        "d̂ ≡ 0": any(all(plotdata.spectrum_curve(r) is None for r in rs)
                                     for rs in groups.values()),
                        "truth": ctrl is not None and any(plotdata.orbit(r) is not None
                                                          for r in groups[ctrl])}[row["when"]]
                name = row["view"].replace("{exp}", exp).replace("{ctrl}", ctrl or "")
                found = [v for v in rrd.views if v.name == name
                         and v.tab == row["tab"].replace("{exp}", exp)]
                assert bool(found) == want, (kind, exp, ctrl, row["view"])
    assert rrd.tabs[-3:] == ["energy", "metrics", "signals"]
    if kind == "hold-personalities":
        assert rrd.tabs[:3] == ["hold · tracking", "hold · phase", "hold · d_hat spectra"]
        assert "hold-2017 · tracking" in rrd.tabs
    if kind == "waves":
        assert "waves · orbit" in rrd.tabs


def test_panels_start_collapsed_and_the_time_panel_is_small(built):
    _, _, rrd = built
    assert rrd.panels["blueprint_panel"] == COLLAPSED
    assert rrd.panels["selection_panel"] == COLLAPSED
    assert rrd.panels["time_panel"] == COLLAPSED


def _table_rows(markdown: str) -> list[list[list[str]]]:
    """Each markdown table as rows of cells (split on unescaped |)."""
    tables, cur = [], []
    for ln in markdown.splitlines() + [""]:
        if ln.startswith("|"):
            cur.append(re.split(r"(?<!\\)\|", ln.strip())[1:-1])
        elif cur:
            tables.append(cur)
            cur = []
    return tables


def test_markdown_tables_are_valid(built):
    kind, report, rrd = built
    docs = [e for e, c in rrd.components.items() if "TextDocument:text" in c]
    assert "/fig/metrics" in docs and "/fig/energy/table" in docs
    n_tables = 0
    for e in docs:
        for table in _table_rows(rrd.text(e)):
            n_tables += 1
            head, sep, *body = table
            assert all(re.fullmatch(r"-{3,}", c.strip()) for c in sep), (e, sep)
            assert len(sep) == len(head) and all(len(r) == len(head) for r in body), (e, head)
            assert all(c.strip() for c in head)
    assert n_tables >= 4
    metrics = rrd.text("/fig/metrics")
    assert "± 0 " not in metrics and "-0.0 " not in metrics and "| -0 |" not in metrics
    assert "[mm]" in metrics and "[m/s³]" in metrics and "[rad²/s]" in rrd.text(
        "/fig/energy/table")
    if kind == "campaign":
        assert "Distribution over trials" in metrics and "more trials in metrics.json" \
            in metrics


def test_every_trial_is_in_the_recording_with_units(built):
    kind, report, rrd = built
    for r in report.results:
        t = r.trial
        base = f"/{t.experiment}/{{q}}/{t.controller}/{t.name}"
        n = len(t.samples_40hz)
        for q, unit in (("depth", "[m]"), ("error", "[m]"), ("membrane", "[deg]")):
            e = base.format(q=q) + ("/z_m" if q == "depth" else "")
            assert rrd.rows[e] == n, e
            assert unit in rrd.components[e]["SeriesLines:names"][0][0]
        if r.dhat is not None:
            e = base.format(q="dhat")
            assert rrd.rows[e] == r.dhat.t_s.size
            assert "[N/s]" in rrd.components[e]["SeriesLines:names"][0][0]
    band = [e for e in rrd.rows if "/band/" in e]
    if kind == "campaign":
        assert {"/hold/band/error/AFFL/median", "/hold/band/error/FL/p05",
                "/hold/band/depth/FL/p95"} <= set(band)
        assert all(rrd.rows[e] == 1000 for e in band)
        drawn = [e for e in rrd.components if e.startswith("/fig/hold/tracking/AFFL/trials/")]
        assert drawn == [] and "/fig/hold/tracking/AFFL/band" in rrd.components
    else:
        assert band == []


def test_paper_personality_line_only_where_it_applies(built):
    kind, _, rrd = built
    text = rrd.text("/fig/metrics")
    assert "expected to look alike" in text  # every report here has paper-personality pairs
    if kind == "hold-personalities":  # ... but not the ada-affl-2017 one
        assert "**Note.** hold: with the `paper` personality" in text
