"""Sensor noise as on a robot: level, colour and supply interference while the motor steps;
the datasheet default draws exactly what it always drew."""

import numpy as np
import pytest

from ada_ground.sim import plant as PL
from ada_ground.sim.batch import simulate
from ada_ground.sim.noise import seed_state
from ada_ground.sim.plant import PlantConfig
from ada_ground.sim.sensor_fast import (
    SN_STEP,
    new_sensor_state,
    read_pressure_pa,
    read_sensor_pa,
)

P0 = 101325.0 + 2500.3


def _reads(cfg: PlantConfig, n: int = 40000, step_share: float = 0.0) -> np.ndarray:
    pv = cfg.to_vector(6.5)
    rng = np.array([seed_state(7, 0)], dtype=np.uint64)
    sn = new_sensor_state()
    sn[SN_STEP] = step_share
    return np.array([read_sensor_pa(P0, pv, rng, sn, 0.025) for _ in range(n)]) - P0


def test_the_default_reading_is_the_datasheets_white_noise_draw_for_draw():
    pv = PlantConfig().to_vector(6.5)
    a = np.array([seed_state(3, 1)], dtype=np.uint64)
    b = a.copy()
    sn = new_sensor_state()
    sn[SN_STEP] = 1.0  # the motor stepped: no effect without motor_noise_pa
    got = [read_sensor_pa(P0, pv, a, sn, 0.025) for _ in range(500)]
    ref = [read_pressure_pa(P0, 6.5, b) for _ in range(500)]
    assert got == ref


def test_level_scale_and_colour():
    white = _reads(PlantConfig(noise_scale=3.0))
    assert white.std() == pytest.approx(np.sqrt(19.5**2 + 1 / 12), rel=0.02)
    tau = 0.2
    red = _reads(PlantConfig(noise_corr_s=tau))
    lag1 = np.corrcoef(red[1:], red[:-1])[0, 1]
    assert lag1 == pytest.approx(np.exp(-0.025 / tau), abs=0.01)  # AR(1), same RMS
    assert red.std() == pytest.approx(6.5, rel=0.05)


def test_supply_interference_scales_with_the_motors_share_of_its_budget():
    quiet = _reads(PlantConfig(motor_noise_pa=20.0), step_share=0.0)
    half = _reads(PlantConfig(motor_noise_pa=20.0), step_share=0.5)
    assert quiet.std() == pytest.approx(6.5, rel=0.03)
    assert half.std() == pytest.approx(np.sqrt(6.5**2 + 10.0**2), rel=0.03)


def test_dives_with_louder_sensors_step_more():
    quiet = simulate({"CTRL_KIND": 0}, personality="ada-affl-2017", trials=2, seed=1)
    loud = simulate({"CTRL_KIND": 0}, personality="ada-affl-2017", trials=2, seed=1,
                    plant={"noise_scale": 4.0})
    steps = lambda r: np.abs(r.records[:, 400:, 18]).mean()  # noqa: E731 (R_STEPS)
    assert steps(loud) > 1.3 * steps(quiet)
    assert PL.RANGES["noise_scale"][0] == 0.0
