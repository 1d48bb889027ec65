"""An ADA running the published firmware, at the port: download-logs records its dump, analyse
report reads it; over a real pseudo-terminal and over ``sim://``, as a user runs them.

The report's numbers are checked against the simulator's own log folder of the same dive
(written from the simulated agent's records the way ``sim run`` writes one); the
captured 40 Hz samples against what the simulated firmware holds in RAM.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ada_ground.logfolder import read_log_folder
from ada_ground.ports.published import LineNoise, PublishedEndpoint
from ada_ground.ports.runner import AgentRunner
from ada_ground.ports.serve import Server
from ada_ground.sim.batch import BatchResult, write_trials
from ada_ground.sim.published import PublishedSketch
from analysis.inputs import load_inputs
from analysis.pipeline import SUMMARY_KEYS, analyse
from firmware_protocol import logfolder as lf
from firmware_protocol import ramlog, textdump
from firmware_protocol.builds import PUBLISHED_BUILD
from firmware_protocol.params import complete
from tests._ground import cli, pty_sending
from tests.test_published_sim import dived

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")
SPEED = 40.0
PRESS_S = 100.0  # agent seconds before it is pressed: 2.5 s for the command to open the port


def serve(endpoint: PublishedEndpoint) -> Server:
    """What `sim serve --build published --pty` runs: the endpoint on a pty, USB serial."""
    return Server(AgentRunner(endpoint, speed=SPEED, baud=0), pty=True).start()


def printed(values: np.ndarray) -> np.ndarray:
    """What ``%f`` put on the wire, read back."""
    return np.array([float(f"{v:f}") for v in values])


def sim_folder(sketch: PublishedSketch, out: Path) -> Path:
    """The simulator's own log folder of the sketch's dive (as `sim run` writes one)."""
    rec = sketch.agent.last_dive_records()
    res = BatchResult("ada-affl-2017", sketch.params, {}, 0, np.zeros(1), rec[None])
    return write_trials(res, out)[0]


def rows(*inputs: Path) -> list[dict[str, object]]:
    return [r.row() for r in analyse(load_inputs(list(inputs))).results]


def same_numbers(a: dict[str, object], b: dict[str, object]) -> bool:
    keys = [*SUMMARY_KEYS, "duration_s", "overshoot_frac", "gear_travel_deg", "fixed_point_m"]
    return all(a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k])
                                and math.isnan(b[k])) for k in keys)


def test_pty_dive_capture_with_a_corrupted_character_then_report(capsys, tmp_path) -> None:
    block = dived(seed=4)[1].sketch.block  # the same seed dives the same dive
    line = 1234  # one character of this line is corrupted in the second block only
    at = len(block) + block.index(b".", sum(len(x) + 1 for x in block.split(b"\n")[:line])) + 3
    wrong = b"7" if block[at:at + 1] != b"7" else b"8"
    sketch = PublishedSketch(seed=4, press_at_s=PRESS_S)
    server = serve(PublishedEndpoint(sketch, LineNoise(corrupt_at={at: wrong[0]})))
    out = tmp_path / "capture"
    try:
        code, stdout, err = cli(capsys, "download-logs", server.pty_path, "--out", str(out))
    finally:
        server.stop()
    assert code == 0, err
    assert "published firmware" in err and "no eeprom.bin" in stdout
    folder = read_log_folder(out)
    meta = folder.meta
    assert meta["source"] == "published" and meta["controller"] == "fl"
    assert meta["params"] == complete(PUBLISHED_BUILD) and lf.EEPROM_BIN not in meta["files"]
    st = meta["capture"]
    # the whole dive was heard: 2560 'dummy' lines and one 'up' per surfacing step
    assert st["noise_lines_skipped"] == dived(seed=4)[0].count(b"\n")
    assert st["disagreeing_lines"] == [line + 1] and st["lines_repaired"] == 1
    assert st["stopped"] == "agreed" and st["copies_min"] >= 2
    assert folder.images[lf.CAPTURE_TXT].startswith(textdump.DUMMY_LINE.encode())
    # bit-exact: the samples are what the simulated firmware holds in RAM, to six decimals
    z, gamma = sketch.ram()
    samples = folder.samples_40hz
    assert np.array_equal(samples["z_m"], printed(z))
    assert np.array_equal(samples["gamma_deg"], printed(gamma))
    ram = ramlog.decode(folder.images[lf.RAM_BIN])
    assert ram.layout == 2 and np.array_equal(ram.samples, samples[["z_m", "gamma_deg"]])
    # analyse report, as the user runs it
    code, _, err = cli(capsys, "analyse", "report", str(out), "--out", str(tmp_path / "r"))
    assert code == 0, err
    (row,) = json.loads((tmp_path / "r" / "metrics.json").read_text())["trials"]
    # the folder and capture.txt alone give the same result
    folder_row, txt_row = rows(out, out / lf.CAPTURE_TXT)
    assert same_numbers(folder_row, txt_row)
    assert row["rms_error_m"] == folder_row["rms_error_m"]
    # ... and the simulator's own folder of the same dive the same numbers, to what the
    # dump's six decimals move them (half a unit: 0.5 um of depth; lambda = 0.8 1/s)
    (own,) = rows(sim_folder(sketch, tmp_path / "sim"))
    dz = 5e-7
    for key, tol in (("rms_error_m", dz), ("steady_state_error_m", dz),
                     ("steady_state_rms_m", dz), ("overshoot_m", dz), ("iae_m_s", 64 * dz),
                     ("bound_m_s3", 0.8**3 * dz), ("settling_time_s", 1e-9),
                     ("duration_s", 1e-9)):
        assert abs(folder_row[key] - own[key]) <= tol, key
    for key in ("energy", "energy_gear_rad2_s"):
        assert folder_row[key] == pytest.approx(own[key], rel=1e-5), key


def test_sim_url_capture_joining_mid_block_with_line_noise(capsys, tmp_path) -> None:
    url = "sim://?build=published&speed=100&seed=5&join=30000&noise=3e-4"
    out = tmp_path / "noisy"
    code, stdout, err = cli(capsys, "download-logs", url, "--out", str(out))
    assert code == 0, err
    folder = read_log_folder(out)
    st = folder.meta["capture"]
    raw = folder.images[lf.CAPTURE_TXT]
    # it joined 30 000 bytes into the dump (a line's tail first), heard no dive noise
    block = dived(seed=5)[1].sketch.block
    assert raw[:100].replace(b"x", b"") in block[30_000:30_200] or raw[50:90] in block
    assert st["noise_lines_skipped"] == 0 and st["bad_lines"] >= 1
    assert st["lines_repaired"] >= 3 and st["lines_repaired"] == len(st["disagreeing_lines"])
    # the same seed in this process dives the same dive: its RAM is what was voted
    z, gamma = dived(seed=5)[1].ram()
    assert np.array_equal(folder.samples_40hz["z_m"], printed(z))
    assert np.array_equal(folder.samples_40hz["gamma_deg"], printed(gamma))
    assert same_numbers(*rows(out, out / lf.CAPTURE_TXT))


def test_connect_shows_what_the_published_firmware_is_doing(capsys) -> None:
    server = serve(PublishedEndpoint(PublishedSketch(seed=4, press_at_s=0.0)))
    try:
        code, stdout, err = cli(capsys, "connect", server.pty_path, "--duration", "2.5")
    finally:
        server.stop()
    assert code == 0, err
    assert "the published firmware (serial text, no MAVLink)" in stdout
    assert "dumping its 40 Hz RAM log" in stdout and "motor steps" in stdout
    assert f"ada-ground download-logs {server.pty_path} --out DIR" in stdout


def _ctrl_c(tmp_path: Path, served_path: str, *args: str, after_s: float
            ) -> tuple[int, str, str]:
    """``ada-ground download-logs`` in its own process, interrupted with SIGINT."""
    proc = subprocess.Popen([sys.executable, "-m", "ada_ground.cli.main", "download-logs",
                             served_path, "--out", str(tmp_path / "ctrl-c"), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        out, err = proc.communicate(timeout=after_s)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    return proc.returncode, out, err


def test_ctrl_c_keeps_a_complete_vote_and_writes_nothing_else(tmp_path) -> None:
    server = serve(PublishedEndpoint(PublishedSketch(seed=4)))
    try:  # 100 copies asked for (5 MB: > 4 s at USB speed); Ctrl-C after a few: they agree
        code, out, err = _ctrl_c(tmp_path, server.pty_path, "--blocks", "100", after_s=6.0)
    finally:
        server.stop()
    assert code == 0, err
    meta = read_log_folder(tmp_path / "ctrl-c").meta
    assert meta["capture"]["stopped"] == "interrupted" and meta["capture"]["copies_min"] >= 2
    with pty_sending(b"") as (path, _):
        code, out, err = _ctrl_c(tmp_path / "second", path, "--published", after_s=3.0)
    lines = [ln for ln in err.splitlines() if ln.startswith("ada-ground: ")]
    assert code == 130 and lines == [f"ada-ground: {path}: capture interrupted: nothing arrived "
                                     "(an ADA running the published firmware prints nothing "
                                     "until its dive starts); nothing written"]
    assert not (tmp_path / "second").exists()
