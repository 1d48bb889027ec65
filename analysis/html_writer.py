"""``report.html``: one self-contained page, figures embedded as base64 PNG, with a table
of contents; the figures follow the recording's choices (analysis.plotdata)."""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from analysis import plotdata as pd_
from analysis.atomic import write_bytes
from analysis.figures import all_figures
from analysis.pipeline import Report
from analysis.tables import Table, all_tables

STYLE = """
body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:.5em 0 .5em;font-size:13px}
th,td{border:1px solid #ccc;padding:3px 7px;text-align:right}
th{background:#f0f0f0}td:nth-child(-n+3){text-align:left}
figure{margin:1em 0 2em}figcaption{font-size:13px;color:#555}
img{max-width:100%}code{background:#f4f4f4;padding:0 3px}
nav{background:#f7f7f7;border:1px solid #ddd;padding:.4em 1.2em;font-size:14px}
nav ol{margin:.3em 0;padding-left:1.4em}.note{background:#fff6d6;padding:.5em .8em}
.tnote{font-size:12px;color:#555;margin:0 0 1.5em}
"""


def anchor(text: str) -> str:
    """An id for a heading."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "x"


def table_html(t: Table) -> str:
    """One table with its title and note."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in t.header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
                   for row in t.rows)
    note = f'<p class="tnote">{html.escape(t.note)}</p>' if t.note else ""
    return (f'<h3 id="{anchor(t.title)}">{html.escape(t.title)}</h3>'
            f"<table><tr>{head}</tr>{body}</table>{note}")


def _zero_dhat_notes(report: Report) -> list[str]:
    """One line per distinct reason, naming every experiment it applies to."""
    by_text: dict[str, list[str]] = {}
    for exp in pd_.experiments(report):
        for ctrl, rs in pd_.groups(report, exp).items():
            if all(pd_.spectrum_curve(r) is None for r in rs):
                by_text.setdefault(pd_.zero_dhat_text(ctrl, rs).replace("**", ""),
                                   []).append(exp)
    return [f"{', '.join(exps)}: {text}" for text, exps in by_text.items()]


INPUTS_LISTED = 3  # more inputs than this in one folder are listed as a range


def _input_lines(report: Report) -> list[str]:
    """The inputs as HTML list items, those of one folder, kind and personality as one
    line with their count and first and last names when there are more than a few."""
    groups: dict[tuple[str, str, str], list[str]] = {}
    for r in report.results:
        t = r.trial
        parent, _, name = t.source.rstrip("/").rpartition("/")
        groups.setdefault((parent, t.kind, t.personality), []).append(name)
    lines = []
    for (parent, kind, pers), names in groups.items():
        where = f"{parent}/" if parent else ""
        what = f"({html.escape(kind)}, {html.escape(pers)})"
        if len(names) <= INPUTS_LISTED:
            lines += [f"<code>{html.escape(where + n)}</code> {what}" for n in names]
        else:
            lines.append(f"<code>{html.escape(where)}</code>: {len(names)} inputs {what}, "
                         f"<code>{html.escape(names[0])}</code> … "
                         f"<code>{html.escape(names[-1])}</code>")
    return lines


def render(report: Report) -> str:
    """The whole page as a string."""
    d = report.differentiator
    figures = all_figures(report)
    tables = all_tables(report)
    figs = "".join(
        f'<figure id="{fid}"><img alt="{html.escape(cap)}" src="data:image/png;base64,'
        f'{base64.b64encode(data).decode()}"><figcaption>{html.escape(cap)}</figcaption>'
        f"</figure>" for fid, cap, data in figures)
    toc = ("<nav><b>Contents</b><ol><li><a href=\"#figures\">Figures</a><ol>"
           + "".join(f'<li><a href="#{fid}">{html.escape(cap.split(";")[0])}</a></li>'
                     for fid, cap, _ in figures)
           + '</ol></li><li><a href="#tables">Tables</a><ol>'
           + "".join(f'<li><a href="#{anchor(t.title)}">{html.escape(t.title)}</a></li>'
                     for t in tables)
           + '</ol></li><li><a href="#inputs">Inputs</a></li></ol></nav>')
    notes = sorted({n for r in report.results for n in r.trial.notes})
    lines = [pd_.paper_personality_note(report)] + _zero_dhat_notes(report)
    sources = "".join(f"<li>{line}</li>" for line in _input_lines(report))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ADA dive analysis</title>
<style>{STYLE}</style></head><body>
<h1>ADA dive analysis</h1>
<p>{pd_.n_trials(len(report.results))}. Errors z̃ = z − z<sub>d</sub>; ż̃ and z̈̃ by one
Savitzky–Golay differentiator for every controller (window {d.window_s:g} s, order
{d.polyorder}); σ of eq. (7). Spectra: one-sided amplitude, mean removed, Hann window,
2/Σw, trimmed to whole profile periods, peaks ≥ 3Δf. Depth and z̃ point down, as in the
paper. See docs/analysis.md.</p>
{"".join(f'<p class="note">{html.escape(n)}</p>' for n in lines if n)}
{"".join(f"<p><b>Note:</b> {html.escape(n)}</p>" for n in notes)}
{toc}
<h2 id="figures">Figures</h2>{figs}
<h2 id="tables">Tables</h2>{"".join(table_html(t) for t in tables)}
<h2 id="inputs">Inputs</h2><ul>{sources}</ul>
</body></html>
"""


def write(report: Report, path: str | Path) -> Path:
    """Write report.html atomically."""
    return write_bytes(path, render(report).encode("utf-8"))
