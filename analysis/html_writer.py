"""``report.html``: one self-contained page, figures embedded as base64 PNG."""

from __future__ import annotations

import base64
import html
from pathlib import Path

from analysis.atomic import write_bytes
from analysis.figures import all_figures
from analysis.pipeline import Report
from analysis.tables import ENERGY_NOTE, Table, all_tables

STYLE = """
body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:13px}
th,td{border:1px solid #ccc;padding:3px 7px;text-align:right}
th{background:#f0f0f0}td:nth-child(-n+3){text-align:left}
figure{margin:1em 0 2em}figcaption{font-size:13px;color:#555}
img{max-width:100%}code{background:#f4f4f4;padding:0 3px}
"""


def table_html(t: Table) -> str:
    """One table with its title."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in t.header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
                   for row in t.rows)
    return f"<h3>{html.escape(t.title)}</h3><table><tr>{head}</tr>{body}</table>"


def render(report: Report) -> str:
    """The whole page as a string."""
    d = report.differentiator
    figs = "".join(
        f'<figure id="{fid}"><img alt="{html.escape(cap)}" src="data:image/png;base64,'
        f'{base64.b64encode(data).decode()}"><figcaption>{html.escape(cap)}</figcaption>'
        f"</figure>" for fid, cap, data in all_figures(report))
    tables = "".join(table_html(t) for t in all_tables(report))
    notes = sorted({n for r in report.results for n in r.trial.notes})
    sources = "".join(f"<li><code>{html.escape(r.trial.source)}</code> ({r.trial.kind}, "
                      f"{html.escape(r.trial.personality)})</li>" for r in report.results)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ADA dive analysis</title>
<style>{STYLE}</style></head><body>
<h1>ADA dive analysis</h1>
<p>{len(report.results)} trial(s). Errors z̃ = z − z<sub>d</sub>; ż̃ and z̈̃ by one
Savitzky–Golay differentiator for every controller (window {d.window_s:g} s, order
{d.polyorder}); σ of eq. (7). Spectra: one-sided amplitude, mean removed, Hann window,
2/Σw, trimmed to whole profile periods, peaks ≥ 3Δf. See docs/analysis.md.</p>
{"".join(f"<p><b>Note:</b> {html.escape(n)}</p>" for n in notes)}
<h2>Figures</h2>{figs}
<h2>Tables</h2>{tables}
<p>{html.escape(ENERGY_NOTE)}</p>
<h2>Inputs</h2><ul>{sources}</ul>
</body></html>
"""


def write(report: Report, path: str | Path) -> Path:
    """Write report.html atomically."""
    return write_bytes(path, render(report).encode("utf-8"))
