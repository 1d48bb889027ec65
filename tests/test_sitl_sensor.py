"""The simulated MS5803 on the SITL's SPI bus and the firmware's conversion of its counts."""

from __future__ import annotations

import numpy as np
import pytest

from ada_ground.sim import ms5803
from ada_ground.sitl import lockstep
from ada_ground.sitl.agent import RefusedError, SitlAgent
from firmware_protocol.dive import DiveState

PROM = np.array(ms5803.PROM_DEFAULT, dtype=np.int64)


def test_the_compiled_inverse_gives_ms5803_counts_exactly():
    rng = np.random.default_rng(5)
    p = rng.uniform(1_000.0, 130_000.0, 3000)
    t = np.concatenate([rng.uniform(-30.0, 60.0, 2000), rng.uniform(19.0, 21.0, 1000)])
    d1, d2 = ms5803.counts(p, t)
    mine = np.array([lockstep.counts(a, b, PROM) for a, b in zip(p, t, strict=True)])
    assert np.array_equal(mine[:, 0], d1) and np.array_equal(mine[:, 1], d2)


def test_the_firmware_reads_the_plant_through_spi():
    """Each loop converts D1 and D2 at the parameter's OSR and gets the plant's counts."""
    agent = SitlAgent(plant={"temperature_c": 10.0, "z0_m": 0.2}, seed=2)
    for _ in range(5):
        agent.step()
        p, t = ms5803.compensate(agent.io.d1, agent.io.d2)
        assert agent.io.p_pa == int(p) and agent.io.temp_cdeg == round(float(t) * 100)
    assert agent.io.osr == 4096 and agent.io.conversions == 2 * 5
    assert abs(agent.io.p_pa - (101325 + 998.2 * 9.81 * 0.2)) < 10
    assert abs(agent.io.temp_cdeg - 1000) <= 2


def test_the_firmware_converts_counts_as_the_datasheet():
    """ms5803.compensate of any counts, through every second-order branch (below -15,
    below 20 and above 45 degC)."""
    rng = np.random.default_rng(9)
    p = rng.uniform(1_000.0, 130_000.0, 200)
    t = np.concatenate([rng.uniform(-40.0, -15.0, 50), rng.uniform(-15.0, 20.0, 50),
                        rng.uniform(20.0, 45.0, 50), rng.uniform(45.0, 85.0, 50)])
    d1, d2 = ms5803.counts(p, t)
    want_p, want_t = ms5803.compensate(d1, d2)
    agent = SitlAgent(seed=1)
    for i in range(len(p)):
        agent.sensor_override = (int(d1[i]), int(d2[i]))
        agent.step()
        assert (agent.io.p_pa, agent.io.temp_cdeg) == (int(want_p[i]), round(want_t[i] * 100))


def test_a_prom_crc_mismatch_refuses_every_dive():
    bad = list(ms5803.PROM_DEFAULT)
    bad[7] ^= 0x1  # the CRC nibble no longer matches
    agent = SitlAgent(prom=tuple(bad))
    agent.step()
    with pytest.raises(RefusedError, match="SAFETY PROM CRC-4 mismatch: no dive"):
        agent.arm()
    assert agent.state == DiveState.IDLE
    ok = SitlAgent(prom=tuple(bad), params={"SAFE_PROM_CRC": 0})  # the sketch ignores it
    ok.step()
    ok.arm()
    assert ok.state == DiveState.ARMED
