"""The summary as rich tables in the terminal: fits 80 columns, never cuts a name."""

from __future__ import annotations

from pathlib import Path

from rich import box
from rich.console import Console
from rich.table import Table as RichTable

from analysis import plotdata
from analysis.metrics import mean_std
from analysis.pipeline import Report
from analysis.tables import Table, compensation_table, fleet_table, num, pm

NAME_HEADERS = {"experiment", "controller", "trial", "exp.", "ctrl"}  # never wrapped


def compact_table(report: Report) -> Table:
    """The summary narrowed to what fits a terminal (energy and peak as means)."""
    rows = []
    for g in plotdata.group_keys(report):
        st = report.by_experiment_controller[g]
        exp, ctrl = g.split("/", 1)
        top = mean_std(r.spectrum.peak_freqs_hz[0] for r in report.results
                       if f"{r.trial.experiment}/{r.trial.controller}" == g and r.spectrum
                       and r.spectrum.peaks)
        rows.append((exp, ctrl, str(st["rms_error_m"].n), pm(st["rms_error_m"], 1000),
                     pm(st["steady_state_error_m"], 1000),
                     num(st["settling_time_s"].mean, 3), num(st["energy"].mean, 3),
                     num(top.mean, 2)))
    return Table("Summary (mean ± std over trials; settling, Ē and peak: means)",
                 ("exp.", "ctrl", "n", "RMS z̃ mm", "steady z̃ mm", "settle s",
                  "Ē rad²/s", "d̂ peak Hz"), tuple(rows))


def rich_table(t: Table) -> RichTable:
    """A :class:`analysis.tables.Table`'s body as a compact rich table; name columns keep
    their full width (numbers wrap first when the terminal is narrow). Title and note are
    printed as lines of their own (:func:`print_table`): as rich's title and caption they
    wrap at the table's width, and a narrow table broke them over three lines."""
    rt = RichTable(box=box.SIMPLE_HEAD, padding=(0, 1), collapse_padding=True,
                   pad_edge=False)
    for i, h in enumerate(t.header):
        if h in NAME_HEADERS:
            width = max([len(h)] + [len(r[i]) for r in t.rows])
            rt.add_column(h, justify="left", no_wrap=True, min_width=width)
        else:
            rt.add_column(h, justify="right", overflow="fold")  # wrapped, never cut
    for row in t.rows:
        rt.add_row(*row)
    return rt


def print_table(t: Table, c: Console) -> None:
    """Title, table, note: the title and note as wide as the terminal, not the table."""
    c.print(t.title, style="italic", highlight=False)
    c.print(rich_table(t))
    if t.note:
        c.print(t.note, style="dim", highlight=False)


def print_summary(report: Report, outputs: list[Path], console: Console | None = None) -> None:
    """Summary and modelling-error tables, the energy ratio, then where the outputs are."""
    c = console or Console()
    for t in (compact_table(report), compensation_table(report),
              *(fleet_table(f) for f in report.fleets)):
        print_table(t, c)
    for exp in plotdata.experiments(report):
        ratio = plotdata.energy_ratio(report, exp)
        if ratio == ratio:  # not NaN
            paper = plotdata.paper_ratio(exp)
            c.print(f"{exp}: energy Ē AFFL/FL = {ratio:.3g}"
                    + (f" (paper {paper:.2f})" if paper == paper else ""))
    note = plotdata.paper_personality_note(report)
    if note:
        c.print(note, highlight=False)
    for p in outputs:
        c.print(f"wrote {p}", highlight=False)
