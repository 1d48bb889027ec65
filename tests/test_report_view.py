"""What the researcher reads outside the viewer: the HTML report (contents, figures, the
tables' numbers) and the terminal summary (80 columns, names never cut)."""

from __future__ import annotations

import dataclasses
import html as html_mod
import re

import pytest
from rich.cells import cell_len
from rich.console import Console

from analysis import plotdata
from analysis.html_writer import render
from analysis.metrics import MeanStd
from analysis.pipeline import analyse
from analysis.synthetic import dive
from analysis.tables import energy_table, fixed, pm, summary_table
from analysis.terminal import print_summary
from firmware_protocol.params import Profile


@pytest.fixture(scope="module")
def report():
    trials = [dive(c, p, seed=i + 3 * k, name=f"{c.lower()}-{p}-{i}")
              for k, p in enumerate((Profile.HOLD, Profile.SINE)) for c in ("AFFL", "FL")
              for i in range(2)]
    trials.append(dataclasses.replace(dive("AFFL", seed=9, name="lonely"),
                                      experiment="isobar-test", controller="a-rather-long-"
                                      "label-name"))
    return analyse(trials)


def test_html_has_contents_that_link_to_every_figure_and_table(report):
    page = render(report)
    toc = page.split("<nav>", 1)[1].split("</nav>", 1)[0]
    links = re.findall(r'href="#([^"]+)"', toc)
    ids = set(re.findall(r'id="([^"]+)"', page))
    assert len(links) >= 10 and set(links) <= ids
    for fig in ("depth-hold", "phase-sine", "spectrum-hold", "energy"):
        assert fig in links
    assert page.count("<figure") == len([lk for lk in links if lk in
                                        re.findall(r'<figure id="([^"]+)"', page)])


def test_tables_show_the_ratio_and_no_plus_minus_zero_or_minus_zero(report):
    e = energy_table(report)
    assert e.header[-2:] == ("AFFL/FL", "paper AFFL/FL")
    hold = [r for r in e.rows if r[0] == "hold"]
    ratio = plotdata.energy_ratio(report, "hold")
    assert all(r[-2] == fixed(ratio, 2) and r[-1] == "0.98" for r in hold)
    assert ratio == pytest.approx(report.by_experiment_controller["hold/AFFL"]["energy"].mean
                                  / report.by_experiment_controller["hold/FL"]["energy"].mean)
    lonely = next(r for r in summary_table(report).rows if r[0] == "isobar-test")
    assert all("±" not in c for c in lonely[3:])  # one trial: its value, no "± 0"
    page = html_mod.unescape(render(report))
    cells = re.findall(r"<td>([^<]*)</td>", page)
    assert cells and not [c for c in cells if re.fullmatch(r"-0(\.0+)?( ± .*)?", c)]
    assert "± 0<" not in page and "± 0.0<" not in page


@pytest.mark.parametrize("value,text", [(-0.00004, "0.0000"), (-0.04, "0.0"), (-1.26, "-1.3")])
def test_values_that_round_to_zero_have_no_sign(value, text):
    assert fixed(value, len(text.split(".")[1]) if "." in text else 0) == text


def test_mean_and_std_are_rounded_together():
    assert pm(MeanStd(0.00944, 0.3, 2)) == "0.0 ± 0.3"
    assert pm(MeanStd(32.21, 0.337, 2), std_digits=2) == "32.21 ± 0.34"
    assert pm(MeanStd(-29.47, 1.3, 2), std_digits=1) == "-29 ± 1"
    assert pm(MeanStd(9.25e5, 2.2e4, 2)) == "9.25e+05 ± 2e+04"
    assert pm(MeanStd(7.0, 0.0, 1)) == "7"


def test_energy_axis_is_logarithmic_across_decades():
    lo, hi = plotdata.log_range([9.1e5, 3.9e4, 4.4e4])  # issue 14's 9·10⁵ beside 4·10⁴
    assert (lo, hi) == (1e4, 1e6)


def test_paper_personality_note_in_html_and_terminal(report):
    note = plotdata.paper_personality_note(report)
    assert note and note.startswith("hold, sine: with the `paper` personality")
    assert html_mod.escape(note) in render(report)


def test_terminal_summary_fits_80_columns_without_cutting_names(report):
    console = Console(width=80, record=True, color_system=None)
    print_summary(report, [], console)
    text = console.export_text()
    assert max(cell_len(ln) for ln in text.splitlines()) <= 80
    assert "…" not in text  # no value is cut short either (numbers wrap)
    for name in ("a-rather-long-label-name", "isobar-test", "AFFL"):
        assert any(name in ln for ln in text.splitlines()), name
    assert "hold: energy Ē AFFL/FL = " in text and "(paper 0.98)" in text


def test_terminal_titles_and_notes_are_as_wide_as_the_terminal_not_the_table():
    """One short experiment of FL dives only (the demo's published capture): the tables
    are narrow, and their titles and notes once wrapped at the table's width."""
    console = Console(width=80, record=True, color_system=None)
    print_summary(analyse([dive("FL", seed=i, name=f"fl-{i}") for i in range(2)]), [],
                  console)
    lines = [ln.strip() for ln in console.export_text().splitlines()]
    assert "Modelling error read off the phase portraits (eqs. 8, 19, 20)" in lines
    assert "paper: |d| ≤ 0.05, |ε| ≤ 0.01, about 80 % compensated" in lines


def test_inputs_of_one_folder_are_one_line_with_their_count_and_range():
    many = [dataclasses.replace(dive("FL", seed=i, name=f"t{i}"), source=f"/data/c/trial-{i:03d}")
            for i in range(5)]
    few = [dataclasses.replace(dive("AFFL", seed=7, name="x"), source="/data/one/dive")]
    page = render(analyse(many + few))
    inputs = page.split('id="inputs"', 1)[1]
    items = re.findall(r"<li>(.*?)</li>", inputs)
    assert len(items) == 2
    assert "5 inputs" in items[0] and "trial-000" in items[0] and "trial-004" in items[0]
    assert "trial-002" not in items[0]
    assert "/data/one/dive" in items[1]


def test_labelled_peaks_are_the_strongest_that_do_not_overlap():
    from analysis.spectrum import Peak

    def pk(f: float, a: float) -> Peak:
        return Peak(f, a, f, a)

    # strongest first, as the spectrum lists them; 0.383 Hz is 0.02 of a 2 Hz axis from 0.342
    peaks = [pk(0.096, 5e-5), pk(0.342, 1.2e-5), pk(0.383, 1.1e-5), pk(0.198, 8e-6),
             pk(1.5, 5e-6), pk(2.5, 4e-6)]
    got = [p.freq_hz for p in plotdata.labelled_peaks(peaks, 2.0)]
    assert got == [0.096, 0.342, 0.198, 1.5]  # 0.383 would overlap; 2.5 Hz is off the axis
    assert [p.freq_hz for p in plotdata.labelled_peaks(peaks, 2.0, n=2)] == [0.096, 0.342]


def test_counts_of_trials_read_as_words_in_titles_and_banners():
    assert (plotdata.n_trials(1), plotdata.n_trials(3)) == ("1 trial", "3 trials")
    assert (plotdata.n_trials(100, 12), plotdata.n_trials(3, 3)) == ("12 of 100 trials",
                                                                    "3 trials")
    one = analyse([dive("FL", seed=1, name="fl-1")])
    page = render(one)
    assert "FL: d̂ ≡ 0 in its one trial" in page and "trial(s)" not in page
    three = analyse([dive("FL", seed=i, name=f"fl-{i}") for i in range(3)])
    assert "FL: d̂ ≡ 0 in all 3 trials" in render(three)


def test_every_table_lists_its_groups_in_the_figures_order():
    """The paper's experiments first (hold, sine, waves), then the rest by name; AFFL
    before FL. Sorted by name, 'hold-2017/…' came before 'hold/…' in the tables while the
    energy figure and the ratios below the table put hold first."""
    from analysis.tables import compensation_table, welch_table
    from analysis.terminal import compact_table

    trials = [dataclasses.replace(dive(c, seed=i, name=f"{e}-{c}"), experiment=e)
              for i, (e, c) in enumerate((e, c) for e in ("waves", "hold-2017", "sine", "hold")
                                         for c in ("FL", "AFFL"))]
    rep = analyse(trials)
    want = [(e, c) for e in ("hold", "sine", "waves", "hold-2017") for c in ("AFFL", "FL")]
    assert [tuple(g.split("/")) for g in plotdata.group_keys(rep)] == want
    for table in (summary_table(rep), energy_table(rep), compact_table(rep), welch_table(rep)):
        assert [row[:2] for row in table.rows] == want, table.title
    assert [row[0] for row in compensation_table(rep).rows] == ["hold", "sine", "waves",
                                                                 "hold-2017"]
