"""``make validation``: docs/validation.md, its figures (docs/img/) and the generated parts
of docs/analysis.md, from the simulator and the analysis code; nothing is typed by hand.

Everything is deterministic for the seeds stated in the text. The work is split so a test
can regenerate a cheap part and compare it with the committed files
(tests/test_validation_doc.py): :func:`ada_ground.experiments.cells.run_cells` (the
paper's experiments),
:func:`ada_ground.experiments.loopstudy.run_cases` (the linear loop against dives),
:func:`ada_ground.experiments.maps.cell_rows` (one column of the maps, against
``docs/img/maps.csv``), :func:`ada_ground.experiments.analysis_doc.blocks`.
"""

from __future__ import annotations

import re
from pathlib import Path

from ada_ground.experiments import analysis_doc, docfigs, validation_text
from ada_ground.experiments.cells import PAPER_GRID, SKETCH_GRID, run_cells, start_traces
from ada_ground.experiments.loopstudy import SWEEPS, run_cases, sweep
from ada_ground.experiments.maps import MapGrid, run_maps
from ada_ground.experiments.sweep import run_sweep
from ada_ground.sim.plan import load_plan

IMG = "img"
MAPS_CSV = "maps.csv"
BEGIN = "<!-- BEGIN generated: {} (make validation) -->"
END = "<!-- END generated: {} -->"


def replace_block(text: str, name: str, body: str) -> str:
    """``text`` with the generated block ``name`` replaced by ``body`` (appended if new)."""
    begin, end = BEGIN.format(name), END.format(name)
    block = f"{begin}\n{body.rstrip()}\n{end}"
    pat = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    if pat.search(text):
        return pat.sub(lambda _: block, text)
    return text.rstrip() + "\n\n" + block + "\n"


def block(text: str, name: str) -> str | None:
    """The body of generated block ``name`` in ``text`` (None if absent)."""
    m = re.search(re.escape(BEGIN.format(name)) + r"\n(.*?)\n" + re.escape(END.format(name)),
                  text, re.S)
    return m.group(1) if m else None


def write_report(out: str | Path, trials: int = 4, seed: int | None = None,
                 analysis_md: str | Path | None = None) -> Path:
    """Run everything; write ``out``, its figures in ``out``'s folder/img, the maps CSV
    and (when given) the generated blocks of docs/analysis.md."""
    path = Path(out)
    img = path.parent / IMG
    img.mkdir(parents=True, exist_ok=True)
    cells = run_cells(trials=trials, seed=seed)
    cases = run_cases()
    sweeps = {name: {(c.personality, c.controller): sweep(c, name, vals) for c in cases
                     if not (name == "CTRL_PHI" and c.controller == "fl")}
              for name, vals in SWEEPS.items()}
    maps = run_maps(MapGrid())
    maps.to_csv(img / MAPS_CSV, index=False, float_format="%.10g")
    plans = [load_plan(n) for n in ("hold", "sine")]
    paper_sweep = run_sweep(plans, PAPER_GRID, personality="paper", trials=trials, seed=1)
    sketch_sweep = run_sweep(plans, SKETCH_GRID, personality="ada-affl-2017", trials=trials,
                             seed=1)
    figures = validation_text.FIGURES
    _write(img / figures["start"], docfigs.start_comparison(*start_traces(trials)))
    _write(img / figures["poles"], docfigs.pole_sweeps(cases, sweeps))
    _write(img / figures["overlay"], docfigs.spectra_overlay(cases))
    for key, (cols, title, fmt, norm) in validation_text.MAP_FIGURES.items():
        _write(img / figures[key], docfigs.heatmaps(maps, cols, title, fmt, norm,
                                                    cmap="RdBu_r" if norm == "center"
                                                    else "viridis"))
    _write(img / figures["observations"], docfigs.observations_map(maps))
    text = validation_text.render(cells, cases, maps, paper_sweep, sketch_sweep, trials, seed)
    path.write_text(text, encoding="utf-8")
    if analysis_md is not None:
        doc = Path(analysis_md)
        body = doc.read_text(encoding="utf-8")
        for name, content in analysis_doc.blocks().items():
            body = replace_block(body, name, content)
        _write(doc.parent / IMG / analysis_doc.ALIASING_PNG, analysis_doc.aliasing_png())
        doc.write_text(body, encoding="utf-8")
    return path


def _write(path: Path, data: bytes) -> None:
    path.write_bytes(data)
