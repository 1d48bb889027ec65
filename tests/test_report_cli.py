"""`ada-ground analyse report` end to end: simulated dives of both controllers, and a
published-firmware EEPROM image + serial text dump."""

import base64
import json
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from ada_ground.cli.main import app, main
from firmware_protocol import textdump

ROOT = Path(__file__).resolve().parents[1]
RERUN = str(Path(sys.executable).with_name("rerun"))
TRIAL_KEYS = ("trial", "controller", "experiment", "rms_error_m", "steady_state_error_m",
              "settling_time_s", "energy", "dhat_peaks_hz")
runner = CliRunner()


def invoke(*args: str) -> str:
    res = runner.invoke(app, list(args), catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return res.output


@pytest.fixture(scope="module")
def sims(tmp_path_factory):
    base = tmp_path_factory.mktemp("sims")
    for plan, trials in (("hold", 2), ("sine", 1)):
        for ctrl in ("affl", "fl"):
            invoke("sim", "run", "--plan", str(ROOT / "plans" / f"{plan}.toml"),
                   "--controller", ctrl, "--trials", str(trials), "--out",
                   str(base / f"{plan}-{ctrl}"))
    return base


def test_report_on_simulated_dives_of_both_controllers(sims, tmp_path):
    out = tmp_path / "report"
    text = invoke("analyse", "report", *sorted(str(p) for p in sims.iterdir()),
                  "--out", str(out))
    assert "Summary" in text and "wrote" in text
    doc = json.loads((out / "metrics.json").read_text())
    trials = doc["trials"]
    assert len(trials) == 6
    for t in trials:
        assert all(k in t for k in TRIAL_KEYS), t.keys()
        assert t["rms_error_m"] > 0 and t["energy"] > 0
        assert t["dhat_source"] == "replay" and t["dhat_aliased"] is False  # 40 Hz first
        assert t["energy_rate_hz"] == 2.0 and t["energy_loop_rad2_s"] > t["energy"]
        if t["controller"] == "AFFL":
            # the logged 2 Hz d_hat is the replay's, to the EEPROM v2 LSB of 2e-5 N/s
            assert t["dhat_peaks_hz"] and t["dhat_replay_max_diff_n_s"] <= 1.0001e-5
        else:
            assert t["dhat_peaks_hz"] == []  # FL: d_hat = 0
    assert {(t["experiment"], t["controller"]) for t in trials} == {
        ("hold", "AFFL"), ("hold", "FL"), ("sine", "AFFL"), ("sine", "FL")}
    s = doc["summary"]
    assert s["by_controller"]["AFFL"]["rms_error_m"]["n"] == 3
    assert s["by_experiment_controller"]["hold/FL"]["energy"]["n"] == 2
    assert set(s["compensated_share"]) == {"hold", "sine"}
    sine = next(t for t in trials if t["experiment"] == "sine" and t["controller"] == "AFFL")
    assert sine["dhat_df_hz"] == pytest.approx(1 / 60)  # 64 s trimmed to two 30 s periods

    page = (out / "report.html").read_text()
    pngs = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert len(pngs) >= 5 and all(base64.b64decode(p)[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    for needle in ("depth-hold", "depth-sine", "phase-hold", "phase-sine", "spectrum",
                   "Motor energy", "Ē, γ = motor angle"):
        assert needle in page
    assert "http" not in page.split("<body>")[1]  # self-contained

    done = subprocess.run([RERUN, "rrd", "verify", str(out / "report.rrd")],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert not list(out.glob("*.tmp-*"))


def test_report_on_published_firmware_image_and_text_dump(tmp_path):
    dive = tmp_path / "dive"
    invoke("sim", "run", "--plan", str(ROOT / "plans" / "hold.toml"), "--controller", "fl",
           "--personality", "ada-affl-2017", "--trials", "1", "--out", str(dive))
    folder = dive / "trial-000"
    image = tmp_path / "ada_eeprom.bin"
    image.write_bytes((folder / "eeprom.bin").read_bytes())
    samples = pd.read_parquet(folder / "samples_40hz.parquet")
    capture = textdump.encode(samples["z_m"].to_numpy(), samples["gamma_deg"].to_numpy(), 3)
    dump = tmp_path / "serial.txt"
    dump.write_bytes(b"dummy\r\n" * 10 + capture[30_000:])  # joined mid-block
    out = tmp_path / "out"
    invoke("analyse", "report", str(image), str(dump), "--out", str(out))
    doc = json.loads((out / "metrics.json").read_text())
    kinds = {t["kind"]: t for t in doc["trials"]}
    assert set(kinds) == {"eeprom-v1", "textdump"}
    assert {t["controller"] for t in doc["trials"]} == {"FL"}  # published build: phi = 0
    e2, e40 = kinds["eeprom-v1"], kinds["textdump"]
    # one dive, one energy: both at the common 2 Hz (the EEPROM's 1e-4 deg truncation
    # of gamma is all that differs); the every-loop energy only where 40 Hz exists
    assert e2["energy_rate_hz"] == e40["energy_rate_hz"] == 2.0
    assert e2["energy"] == pytest.approx(e40["energy"], rel=1e-3)
    assert e2["energy_loop_rad2_s"] is None and e40["energy_loop_rad2_s"] > 5 * e40["energy"]
    assert e2["dhat_source"] is None or e2["dhat_aliased"] is True
    # the same dive seen at 2 Hz and 40 Hz: the same steady-state error
    assert e2["steady_state_error_m"] == pytest.approx(e40["steady_state_error_m"], abs=2e-3)
    assert e40["dhat_source"] == "replay" and e40["dhat_peaks_hz"] == []
    assert (out / "report.rrd").stat().st_size > 0 and (out / "report.html").exists()


def test_bad_input_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    bad = tmp_path / "nothing.bin"
    bad.write_bytes(b"\x00\x01" * 10)
    monkeypatch.setattr(sys, "argv", ["ada-ground", "analyse", "report", str(bad), "--out",
                                      str(tmp_path / "o")])
    with pytest.raises(SystemExit) as info:
        main()
    err = capsys.readouterr().err
    assert info.value.code == 2
    assert err.startswith("ada-ground: ") and str(bad) in err
    assert len(err.strip().splitlines()) == 1


def test_serve_binds_loopback_only(tmp_path):
    from ada_ground.cli.analyse import serve_command
    cmd = serve_command(tmp_path / "report.rrd", 9090, 9876)
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" and "--web-viewer" in cmd
    assert "0.0.0.0" not in cmd and cmd[-1].endswith("report.rrd")
