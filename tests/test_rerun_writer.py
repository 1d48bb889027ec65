"""report.rrd read back with rerun's own tools: entities, row counts, blueprint."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from analysis.pipeline import analyse
from analysis.rerun_writer import write_recording
from analysis.synthetic import dive
from firmware_protocol.params import Profile

RERUN = str(Path(sys.executable).with_name("rerun"))
CHUNK_RE = re.compile(r"with (\d+) rows .* - (/\S+) - data columns: \[([^\]]*)\]")


def rrd_rows(path: Path) -> dict[str, tuple[int, str]]:
    """entity -> (rows, columns) from `rerun rrd print` (summed over chunks)."""
    out = subprocess.run([RERUN, "rrd", "print", str(path)], capture_output=True, text=True,
                         check=True, timeout=60).stdout
    rows: dict[str, tuple[int, str]] = {}
    for n, entity, cols in CHUNK_RE.findall(out):
        prev = rows.get(entity, (0, ""))
        rows[entity] = (prev[0] + int(n), (prev[1] + " " + cols).strip())
    return rows


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    trials = [dive("AFFL", seed=0), dive("FL", seed=1), dive("AFFL", Profile.SINE, seed=2),
              dive("FL", Profile.SINE, seed=3, duration_s=32.0)]
    out = tmp_path_factory.mktemp("rrd") / "report.rrd"
    return write_recording(analyse(trials), out), trials


def test_recording_verifies_and_no_temp_file_is_left(recording):
    path, _ = recording
    done = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert [p.name for p in path.parent.iterdir()] == ["report.rrd"]


def test_every_trial_series_has_all_its_samples(recording):
    path, trials = recording
    rows = rrd_rows(path)
    for t in trials:
        n40 = len(t.samples_40hz)
        base = f"/{t.experiment}/{{q}}/{t.controller}/{t.name}"
        for q in ("depth", "error", "membrane"):
            entity = base.format(q=q) + ("/z_m" if q == "depth" else "")
            assert entity in rows, entity
            assert rows[entity][0] == n40 + 1  # samples + the static SeriesLines row
            assert "Scalars:scalars" in rows[entity][1]
        assert rows[base.format(q="depth") + "/z_d_m"][0] == n40 + 1
    affl = trials[0]
    assert rows[f"/hold/dhat/AFFL/{affl.name}"][0] == len(affl.records_2hz) + 1
    assert "LineStrips2D" in rows[f"/fig/hold/phase/AFFL/trials/{affl.name}"][1]
    assert "LineStrips2D" in rows[f"/fig/hold/spectrum/AFFL/trials/{affl.name}"][1]
    assert "Points2D" in rows["/fig/hold/phase/AFFL/origin/ring"][1]
    assert "TextDocument" in rows["/fig/metrics"][1]
    assert "TextDocument" in rows["/fig/energy/table"][1]


def test_default_blueprint_is_stored(recording):
    path, _ = recording
    out = subprocess.run([RERUN, "rrd", "print", str(path)], capture_output=True, text=True,
                         check=True, timeout=60).stdout
    assert "Blueprint" in out and "/viewport" in out
    assert out.count("TimeSeriesView") + out.count("ViewBlueprint") > 0
