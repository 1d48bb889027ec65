"""docs/validation.md and the generated parts of docs/analysis.md are what the code
produces: cheap parts are regenerated here for the documented seeds and must appear in
the committed files verbatim (rerun `make validation` when this fails)."""

import math
import re
from pathlib import Path

import pandas as pd
import pytest

from ada_ground.experiments import analysis_doc, validation_science, validation_text
from ada_ground.experiments.cells import run_cells
from ada_ground.experiments.loopstudy import run_cases
from ada_ground.experiments.maps import MapGrid, cell_rows
from ada_ground.experiments.validate import block

DOCS = Path(__file__).resolve().parents[1] / "docs"
VALIDATION = (DOCS / "validation.md").read_text(encoding="utf-8")
ANALYSIS = (DOCS / "analysis.md").read_text(encoding="utf-8")
STALE = "is stale: run `make validation` and commit docs/"


def test_the_holding_table_is_what_the_simulator_gives_now():
    table = validation_text.experiment_table(run_cells(["hold"]))
    assert table in VALIDATION, "docs/validation.md section 1 " + STALE


def test_the_closed_loop_section_is_what_the_analysis_gives_now():
    text = validation_science.loop_section(run_cases(), validation_text.FIGURES)
    assert text in VALIDATION, "docs/validation.md section 5 " + STALE


def test_one_column_of_the_maps_matches_the_committed_csv():
    committed = pd.read_csv(DOCS / "img" / "maps.csv")
    rows = cell_rows("paper", "hold", 21300.0, 1.0, MapGrid())
    for row in rows:
        ref = committed[(committed["personality"] == "paper") & (committed["plan"] == "hold")
                        & (committed["step_rate"] == 21300.0)
                        & (committed["noise_scale"] == 1.0) & (committed["phi"] == row["phi"])]
        assert len(ref) == 1, "docs/img/maps.csv " + STALE
        for key, value in row.items():
            got = ref.iloc[0][key]
            if isinstance(value, float) and not isinstance(value, bool):
                assert (math.isnan(value) and math.isnan(got)) or got == pytest.approx(
                    value, rel=1e-9, abs=1e-12), f"maps.csv {key} " + STALE
            else:
                assert got == value, f"maps.csv {key} " + STALE


def test_analysis_md_holds_the_generated_blocks_and_the_differentiators_gains():
    for name in ("analysis-differentiator", "analysis-energy", "analysis-waves",
                 "analysis-sims"):
        assert block(ANALYSIS, name), f"docs/analysis.md block {name} " + STALE
    assert block(ANALYSIS, "analysis-differentiator") == analysis_doc.differentiator_block(), \
        "docs/analysis.md differentiator block " + STALE


def test_every_figure_the_docs_show_exists():
    for doc in (VALIDATION, ANALYSIS):
        for png in re.findall(r"\]\((img/[^)]+\.png)\)", doc):
            assert (DOCS / png).is_file(), f"{png} missing: run `make validation`"
    assert set(validation_text.FIGURES.values()) <= {
        p.name for p in (DOCS / "img").glob("*.png")}
