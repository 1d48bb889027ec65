"""Loading inputs: log folders, published-firmware EEPROM image and text dump, errors."""

import json

import numpy as np
import pandas as pd
import pytest

from ada_ground.logfolder import write_log_folder
from analysis.errors import InputError
from analysis.inputs import load_inputs
from firmware_protocol import eeprom_v1, ramlog, textdump
from firmware_protocol import logfolder as lf
from firmware_protocol.board import STEP_DEG
from firmware_protocol.builds import PUBLISHED_BUILD as PUBLISHED
from firmware_protocol.params import complete

N = 2560
T40 = np.arange(N) * 0.025


def dive_values():
    z = 0.25 * (1 - np.exp(-T40 / 3.0))
    # on the gear's step grid, as the firmware's gamma is (count * 3/256 - 57.5)
    gamma = np.round((5 * np.sin(T40) + 57.5) / STEP_DEG) * STEP_DEG - 57.5
    return z, gamma


def write_folder(path, controller="affl", plan_name="hold"):
    z, gamma = dive_values()
    samples = pd.DataFrame({"t_s": T40, "z_m": z, "gamma_deg": gamma})
    rec = samples.iloc[::20].reset_index(drop=True).assign(zdot_m_s=0.0, alpha_cmd_deg=0.0)
    meta = lf.build_meta(source="sim", personality="paper", controller=controller,
                         params=complete({"CTRL_KIND": 1 if controller == "affl" else 0}),
                         plan={"name": plan_name}, seed=1, firmware="test")
    ram = ramlog.encode(ramlog.from_values(z, gamma))
    return write_log_folder(path, {lf.RAM_BIN: ram},
                            {lf.RECORDS_2HZ: rec, lf.SAMPLES_40HZ: samples}, meta)


def test_log_folder_and_run_directory(tmp_path):
    write_folder(tmp_path / "run" / "trial-000")
    write_folder(tmp_path / "run" / "trial-001", controller="fl")
    trials = load_inputs([tmp_path / "run"])
    assert [t.controller for t in trials] == ["AFFL", "FL"]
    assert {t.experiment for t in trials} == {"hold"} and trials[0].kind == "logfolder"
    assert len(trials[0].samples_40hz) == N and len(trials[0].records_2hz) == 128
    write_folder(tmp_path / "other" / "trial-000")
    names = [t.name for t in load_inputs([tmp_path / "run", tmp_path / "other"])]
    assert len(set(names)) == 3 and "run-trial-000" in names and "other-trial-000" in names


def test_corrupt_folder_names_the_file(tmp_path):
    d = write_folder(tmp_path / "f")
    (d / lf.SAMPLES_40HZ).write_bytes(b"garbage")
    with pytest.raises(InputError, match="samples_40hz.parquet"):
        load_inputs([d])


def test_published_eeprom_image_gets_the_sketch_constants(tmp_path):
    z, gamma = dive_values()
    rec = pd.DataFrame({"z_m": z[::20], "zdot_m_s": 0.01, "alpha_cmd_deg": 0.0,
                        "gamma_deg": gamma[::20]})
    img = tmp_path / "eeprom.bin"
    img.write_bytes(eeprom_v1.encode(eeprom_v1.from_frame(rec)))
    (t,) = load_inputs([img])
    assert t.kind == "eeprom-v1" and t.personality == "ada-affl-2017"
    assert t.controller == "FL"  # the published build has phi = 0
    assert t.params["CTRL_PHI"] == 0.0 and t.params["PROF_DEPTH"] == PUBLISHED["PROF_DEPTH"]
    assert len(t.records_2hz) == 128 and t.records_2hz["t_s"].iloc[-1] == pytest.approx(63.5)
    np.testing.assert_allclose(t.records_2hz["z_m"], z[::20], atol=1e-4)
    assert t.samples_40hz is None and "published firmware constants" in t.notes[0]


def test_text_dump_captured_mid_block(tmp_path):
    z, gamma = dive_values()
    data = textdump.encode(z, gamma, repeats=2)
    dump = tmp_path / "capture.txt"
    dump.write_bytes(b"dummy\r\n" * 3 + data[12345:])
    (t,) = load_inputs([dump])
    assert t.kind == "textdump" and len(t.samples_40hz) == N
    np.testing.assert_allclose(t.samples_40hz["z_m"], z, atol=1e-6)


def test_params_file_and_labels(tmp_path):
    z, gamma = dive_values()
    dump = tmp_path / "d.txt"
    dump.write_bytes(textdump.encode(z, gamma))
    pf = tmp_path / "p.json"
    pf.write_text(json.dumps({"params": {"CTRL_PHI": 5.0, "PROF_DEPTH": 0.3}}))
    (t,) = load_inputs([dump], params_file=pf)
    assert t.controller == "AFFL" and t.params["PROF_DEPTH"] == pytest.approx(0.3)
    a, b = load_inputs([dump, dump], labels=["tank-A", "tank-B"])
    assert (a.controller, b.controller) == ("tank-A", "tank-B") and a.name != b.name
    with pytest.raises(InputError, match="--label"):
        load_inputs([dump, dump, dump], labels=["x", "y"])
    pf.write_text('{"CTRL_LAMBDA": 99}')
    with pytest.raises(InputError, match="CTRL_LAMBDA"):
        load_inputs([dump], params_file=pf)


@pytest.mark.parametrize("content", [None, b"", bytes(range(256)) * 3])
def test_unreadable_inputs_name_the_path(tmp_path, content):
    p = tmp_path / "thing"
    if content is None:
        p.mkdir()
    else:
        p.write_bytes(content)
    with pytest.raises(InputError) as info:
        load_inputs([p])
    assert str(p) in str(info.value)
    with pytest.raises(InputError, match="no such file"):
        load_inputs([tmp_path / "missing"])


def test_partial_dump_drops_unrecovered_samples_and_says_so(tmp_path):
    z, gamma = dive_values()
    data = textdump.encode(z, gamma)
    dump = tmp_path / "tail.txt"
    dump.write_bytes(data[-30_000:])  # only the end of one block was captured
    (t,) = load_inputs([dump])
    n = len(t.samples_40hz)
    assert 100 < n < N and t.samples_40hz["t_s"].iloc[-1] == pytest.approx(T40[-1])
    assert any(f"{N - n} samples unrecovered" in note for note in t.notes)
