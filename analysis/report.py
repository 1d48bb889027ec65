"""The edge that ``analyse report`` calls: load inputs, analyse, write the three outputs."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from analysis import html_writer, metrics_json, rerun_writer
from analysis.atomic import ensure_dir
from analysis.errors import InputError
from analysis.fleet import FleetDive, compare
from analysis.inputs import Trial, load_inputs
from analysis.pipeline import Report, TrialResult, analyse
from analysis.residual import pair
from firmware_protocol import fleetfolder
from firmware_protocol.errors import ProtocolError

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


def fleet_dives(report: Report) -> tuple[FleetDive, ...]:
    """One comparison per fleet folder among the inputs: trials whose log folders sit
    beside a fleet.json (docs/fleet.md), aligned by the dive starts it records."""
    groups: dict[Path, list[TrialResult]] = {}
    for r in report.results:
        parent = Path(r.trial.source).parent
        if (parent / fleetfolder.FLEET_JSON).is_file():
            groups.setdefault(parent, []).append(r)
    out = []
    for folder, results in sorted(groups.items()):
        path = folder / fleetfolder.FLEET_JSON
        try:
            doc = fleetfolder.load(path.read_bytes())
        except OSError as exc:
            raise InputError(path, f"cannot read: {exc.strerror}") from None
        except ProtocolError as exc:
            raise InputError(path, str(exc)) from None
        if len(results) >= 2:
            out.append(compare(folder.name, results, fleetfolder.dive_starts(doc["agents"])))
    return tuple(out)


def run(inputs: Sequence[str | Path], out_dir: str | Path, labels: Sequence[str] = (),
        params_file: str | Path | None = None, force: bool = False,
        companions: Callable[[Sequence[Trial]], Sequence[Trial]] | None = None
        ) -> tuple[Report, Written]:
    """Load, analyse and write; returns the report and the output paths (``force``: read
    EEPROM v1 images that fail the plausibility check). ``companions`` (``--sim``) adds a
    fitted-simulated twin ``{name}-sim`` per trial; the report then holds the residual of
    each pair."""
    trials = load_inputs(inputs, labels, params_file, force)
    twins = list(companions(trials)) if companions is not None else []
    report = analyse([*trials, *twins])
    if twins:
        report = replace(report, fitted=pair(report.results))
    report = replace(report, fleets=fleet_dives(report))
    return report, write_all(report, out_dir)
