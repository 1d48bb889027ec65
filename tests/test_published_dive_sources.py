"""One published-build dive, three ways in: a log folder, the bare EEPROM image, the serial
text dump. Each is the same dive, so each gets the same controller, experiment,
personality and parameters, and the 40 Hz sources the same tracking metrics."""

from __future__ import annotations

from pathlib import Path

import pytest

from ada_ground.sim.batch import simulate, write_trials
from analysis.inputs import load_inputs
from analysis.pipeline import analyse_trial
from firmware_protocol import logfolder as lf
from firmware_protocol import ramlog, textdump
from firmware_protocol.builds import PUBLISHED_BUILD, PUBLISHED_PERSONALITY
from firmware_protocol.params import Controller, complete, controller_of


@pytest.fixture(scope="module")
def sources(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("published")
    res = simulate(PUBLISHED_BUILD, personality=PUBLISHED_PERSONALITY, trials=1, seed=4,
                   trim_sd_cm3=0.1)
    folder = write_trials(res, out / "sim")[0]
    eeprom = out / "ADA_EEPROM.bin"
    eeprom.write_bytes((folder / lf.EEPROM_BIN).read_bytes())
    ram = ramlog.to_frame(ramlog.decode((folder / lf.RAM_BIN).read_bytes()))
    dump = out / "capture.txt"
    dump.write_bytes(textdump.encode(ram["z_m"].to_numpy(), ram["gamma_deg"].to_numpy(),
                                     repeats=2))
    return {"folder": folder, "eeprom": eeprom, "dump": dump}


def test_the_published_build_runs_plain_fl() -> None:
    assert controller_of(complete(PUBLISHED_BUILD)) is Controller.FL


def test_every_source_gets_the_same_labels(sources: dict[str, Path]) -> None:
    trials = {k: load_inputs([p])[0] for k, p in sources.items()}
    labels = {k: (t.controller, t.experiment, t.personality) for k, t in trials.items()}
    assert set(labels.values()) == {("FL", "hold", PUBLISHED_PERSONALITY)}, labels
    params = {k: t.params for k, t in trials.items()}
    assert params["folder"] == params["eeprom"] == params["dump"]
    assert {t.kind for t in trials.values()} == {"logfolder", "eeprom-v1", "textdump"}


def test_the_40hz_sources_give_the_same_metrics(sources: dict[str, Path]) -> None:
    folder, dump = (analyse_trial(load_inputs([sources[k]])[0]) for k in ("folder", "dump"))
    for name in ("rms_error_m", "steady_state_error_m", "steady_state_rms_m", "iae_m_s",
                 "settling_time_s", "overshoot_m"):
        a, b = getattr(folder.metrics, name), getattr(dump.metrics, name)
        assert a == pytest.approx(b, abs=2e-6), name  # the dump prints six decimals
    eeprom = analyse_trial(load_inputs([sources["eeprom"]])[0])
    assert eeprom.metrics.steady_state_error_m == pytest.approx(
        folder.metrics.steady_state_error_m, abs=1e-3)  # 2 Hz records of the same dive
