"""The edge that ``analyse report`` calls: load inputs, analyse, write the three outputs."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from analysis import html_writer, metrics_json, rerun_writer
from analysis.atomic import ensure_dir
from analysis.inputs import load_inputs
from analysis.pipeline import Report, analyse

RRD = "report.rrd"
HTML = "report.html"
METRICS = "metrics.json"


@dataclass(frozen=True)
class Written:
    """Where the outputs went."""

    rrd: Path
    html: Path
    metrics: Path

    def paths(self) -> list[Path]:
        return [self.rrd, self.html, self.metrics]


def write_all(report: Report, out_dir: str | Path) -> Written:
    """report.rrd, report.html and metrics.json in ``out_dir`` (each written atomically)."""
    d = ensure_dir(out_dir)
    return Written(rerun_writer.write_recording(report, d / RRD),
                   html_writer.write(report, d / HTML), metrics_json.write(report, d / METRICS))


def run(inputs: Sequence[str | Path], out_dir: str | Path, labels: Sequence[str] = (),
        params_file: str | Path | None = None, force: bool = False
        ) -> tuple[Report, Written]:
    """Load, analyse and write; returns the report and the output paths (``force``: read
    EEPROM v1 images that fail the plausibility check)."""
    report = analyse(load_inputs(inputs, labels, params_file, force))
    return report, write_all(report, out_dir)
