"""analyse identify recovers known plants within its stated uncertainty; the plant file
drives sim run --plant and analyse report --sim."""

import json
import tomllib
from dataclasses import asdict

import pytest
from typer.testing import CliRunner

from ada_ground.cli.main import app
from ada_ground.errors import UsageError
from ada_ground.experiments.trials import batch_trials
from ada_ground.sim.batch import simulate
from ada_ground.sim.plant import PlantConfig
from analysis.identify import identify, priors_from
from firmware_protocol.builds import PUBLISHED_BUILD

PRIORS = priors_from(asdict(PlantConfig()))
K = 3.0  # |estimate − truth| ≤ K standard deviations (99.7 % for a Gaussian error)


def _within(est, truth: float) -> None:
    assert abs(est.value - truth) <= K * est.sd + 1e-9, (est, truth)


def _fit(params, personality, plant, trials=4, seed=1):
    res = simulate(params, personality=personality, plant=plant, trials=trials, seed=seed)
    return identify(batch_trials(res, "hold"), PRIORS)


def test_paper_dives_from_the_surface_reveal_trim_drag_added_mass_noise_and_step_rate():
    idf = _fit({"CTRL_KIND": 1}, "paper", {"trim_cm3": 0.8, "drag_coef": 0.9})
    _within(idf.trim_cm3, 0.8)
    assert idf.trim_cm3.sd < 0.05  # cm³: the trim is what a hold shows best
    _within(idf.drag_coef, 0.9)
    _within(idf.added_mass_coef, 0.5)
    _within(idf.noise_pa, 1.2)  # the datasheet's OSR 4096
    _within(idf.step_rate_steps_s, 2500.0)
    assert idf.noise_corr_s.value == 0.0 and idf.z0_m.value == 0.0


def test_published_dives_reveal_a_louder_sensor_and_their_start_depth():
    idf = _fit(PUBLISHED_BUILD, "ada-affl-2017",
               {"trim_cm3": -0.5, "drag_coef": 0.6, "noise_scale": 3.0, "z0_m": 0.4})
    _within(idf.trim_cm3, -0.5)
    _within(idf.added_mass_coef, 0.5)
    _within(idf.noise_pa, 3 * 6.5)
    _within(idf.z0_m, 0.4)
    _within(idf.step_rate_steps_s, 2500.0)


def test_coloured_noise_and_supply_interference_are_told_apart():
    idf = _fit({**PUBLISHED_BUILD, "CTRL_PHI": 0.3}, "ada-affl-2017",
               {"trim_cm3": 0.2, "noise_corr_s": 0.1, "motor_noise_pa": 15.0, "z0_m": 0.4})
    _within(idf.noise_corr_s, 0.1)
    _within(idf.motor_noise_pa, 15.0)
    _within(idf.noise_pa, 6.5)
    _within(idf.trim_cm3, 0.2)


def test_identify_writes_a_plant_file_that_sim_and_report_take(tmp_path):
    runner = CliRunner()

    def invoke(*args):
        res = runner.invoke(app, [str(a) for a in args], catch_exceptions=False)
        assert res.exit_code == 0, res.output
        return res.output

    dives, plant = tmp_path / "dives", tmp_path / "plant.toml"
    invoke("sim", "run", "--plan", "hold-2017", "--controller", "fl", "--trials", 2,
           "--out", dives)
    out = invoke("analyse", "identify", dives, "--out", plant)
    assert "trim_cm3" in out and plant.is_file()
    doc = tomllib.loads(plant.read_text())
    assert set(doc) == {"plant", "gains", "uncertainty", "identify"}
    assert doc["gains"]["ACT_STEP_RATE"] == pytest.approx(2500.0, abs=5.0)
    assert doc["uncertainty"]["trim_cm3"] > 0 and doc["identify"]["dives"] == 2
    res = runner.invoke(app, ["analyse", "identify", str(dives), "--out", str(plant)])
    assert isinstance(res.exception, UsageError) and "exists" in str(res.exception)
    invoke("sim", "run", "--plan", "hold-2017", "--plant", plant, "--trials", 1, "--out",
           tmp_path / "fitted")
    meta = json.loads((tmp_path / "fitted" / "trial-000" / "meta.json").read_text())
    assert meta["plant"]["trim_cm3"] == pytest.approx(doc["plant"]["trim_cm3"], abs=0.11)
    invoke("analyse", "report", dives, "--sim", plant, "--out", tmp_path / "report")
    m = json.loads((tmp_path / "report" / "metrics.json").read_text())
    fit = m["summary"]["fitted_simulator"]
    assert [f["trial"] for f in fit] == ["trial-000", "trial-001"]
    assert all(f["rms_depth_m"] < 0.02 for f in fit)  # the twin follows the dive
    assert {t["controller"] for t in m["trials"]} == {"FL", "FL sim"}
    html = (tmp_path / "report" / "report.html").read_text()
    assert "Measured against the fitted simulator" in html
