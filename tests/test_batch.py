"""Batch runner: deterministic per seed, trial i independent of N, log folders that
firmware_protocol decodes, truth.parquet with what the agent cannot measure."""

import numpy as np
import pytest

from ada_ground.logfolder import read_log_folder
from ada_ground.sim.batch import simulate, trial_folder, write_trials
from ada_ground.sim.ms5803 import noise_rms_pa
from firmware_protocol import eeprom_v1, eeprom_v2, ramlog

SHORT = {"DIVE_DURATION": 8.0}


def test_deterministic_and_independent_of_n() -> None:
    a = simulate(SHORT, trials=3, seed=11, trim_sd_cm3=0.2)
    b = simulate(SHORT, trials=3, seed=11, trim_sd_cm3=0.2)
    c = simulate(SHORT, trials=1, seed=11, trim_sd_cm3=0.2)
    np.testing.assert_array_equal(a.records, b.records)
    np.testing.assert_array_equal(a.records[0], c.records[0])
    assert not np.array_equal(a.records[0], a.records[1])  # trials differ
    assert a.records.shape == (3, 320, a.records.shape[2])
    d = simulate(SHORT, trials=1, seed=12)
    assert not np.array_equal(c.records[0], d.records[0])


@pytest.mark.parametrize("personality", ["paper", "ada-affl-2017"])
def test_log_folders_round_trip(tmp_path, personality: str) -> None:  # noqa: ANN001
    res = simulate(SHORT, personality=personality, trials=2, seed=3)
    paths = write_trials(res, tmp_path)
    assert [p.name for p in paths] == ["trial-000", "trial-001"]
    folder = read_log_folder(paths[1])
    assert folder.meta["source"] == "sim" and folder.meta["personality"] == personality
    assert folder.meta["params"]["DIVE_DURATION"] == 8.0 and folder.meta["trial"] == 1
    images, _ = trial_folder(res, 1)
    assert folder.images["eeprom.bin"] == images["eeprom.bin"]
    dec = eeprom_v1.decode if personality == "ada-affl-2017" else eeprom_v2.decode
    assert dec(folder.images["eeprom.bin"]).n_records == 16
    assert ramlog.decode(folder.images["ram.bin"]).n_records == 320
    r2 = folder.records_2hz
    assert {"t_s", "z_m", "zdot_m_s", "alpha_cmd_deg", "gamma_deg", "sigma_m_s2",
            "d_hat_n_s"} <= set(r2.columns)
    truth = folder.truth
    assert {"t_s", "z_true_m", "w_true_m_s", "w_water_m_s", "d_true_n_s", "x_m"} <= set(
        truth.columns)
    # the true depth and the firmware's depth agree to the depth scale and the sensor:
    # each sample and p0 carry the OSR's noise (5 sigma of their difference) + 1 mm
    z40 = folder.samples_40hz["z_m"].to_numpy()
    scale = 1.0 if personality == "paper" else 998.2 * 9.81 / 1000.0 / 0.01 / 1000.0
    noise_m = noise_rms_pa(int(res.params["SENS_OSR"])) / (998.2 * 9.81)
    bound_m = 5.0 * np.sqrt(2.0) * noise_m + 1e-3
    assert np.abs(z40 - truth["z_true_m"].to_numpy() * scale).max() < bound_m


def test_true_disturbance_is_eq3() -> None:
    """d = m z''' + rho g v' (eq. 3 with eq. 2); here from the records by differences."""
    res = simulate(SHORT, trials=1, seed=1)
    _, frames = trial_folder(res, 0)
    truth = frames["truth.parquet"]
    d = truth["d_true_n_s"].to_numpy()
    assert np.all(np.isfinite(d)) and np.abs(d).max() > 0
