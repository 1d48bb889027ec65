"""MS5803-01BA model: datasheet vectors, CRC-4, round trip within resolution, noise."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ada_ground.errors import SensorError
from ada_ground.sim import ms5803 as m

PROM = (0x0000, 46372, 43981, 29059, 27842, 31553, 28165, 0x0A35)


def test_prom_crc_nibble_is_5() -> None:
    assert m.crc4(PROM) == 5 and PROM[7] & 0xF == 5
    assert m.check_prom(PROM) == PROM
    assert m.with_crc(PROM[:7] + (0x0A30,)) == PROM


@pytest.mark.parametrize("word", range(8))
def test_prom_corruption_is_detected(word: int) -> None:
    bad = list(PROM)
    bad[word] ^= 0x0100  # a bit the CRC covers (word 7's high byte, too)
    with pytest.raises(SensorError, match="CRC-4 mismatch"):
        m.check_prom(bad)


def test_bad_prom_shapes() -> None:
    with pytest.raises(SensorError, match="8 words"):
        m.check_prom(PROM[:7])
    with pytest.raises(SensorError, match="16 bits"):
        m.check_prom((0x10000,) + PROM[1:])
    with pytest.raises(SensorError, match="non-zero"):
        m.check_prom(m.with_crc((0, 0, 1, 1, 1, 1, 1, 0)))


@pytest.mark.parametrize("second_order", [False, True])
def test_datasheet_vector(second_order: bool) -> None:
    # physics-notes: 1013.27 mbar at 20.00 degC is D1 = 8 560 517, D2 = 8 077 568
    p_pa, t_c = m.compensate(8_560_517, 8_077_568, PROM, second_order=second_order)
    assert float(p_pa) == 101_327.0 and m.pa_to_mbar(p_pa) == pytest.approx(1013.27)
    assert float(t_c) == 20.00


def test_datasheet_vector_by_hand() -> None:
    # dT = 8077568 - 31553*256 = 0; OFF = 43981*2**16; SENS = 46372*2**15
    off, sens = 43981 * 2**16, 46372 * 2**15
    assert ((8_560_517 * sens >> 21) - off) >> 15 == 101_327


def test_inverse_of_datasheet_point() -> None:
    d1, d2 = m.counts(101_327.0, 20.0)
    assert m.compensate(d1, d2) == (101_327.0, 20.0)
    assert abs(int(d1) - 8_560_517) < 80 and abs(int(d2) - 8_077_568) < 300


def test_second_order_matters_when_cold() -> None:
    d1, d2 = m.counts(101_325.0, -20.0)
    p1, t1 = m.compensate(d1, d2, second_order=False)
    p2, t2 = m.compensate(d1, d2, second_order=True)
    assert float(t2) == pytest.approx(-20.0, abs=0.02)
    assert abs(float(t1) - float(t2)) > 0.1 and abs(float(p1) - float(p2)) > 10


def test_vectorised_round_trip_over_range() -> None:
    p = np.linspace(1_000.0, 130_000.0, 20_000)  # 10 .. 1300 mbar
    t = np.linspace(-40.0, 85.0, 20_000)
    d1, d2 = m.counts(p, t)
    assert d1.shape == (20_000,) and d1.dtype == np.int64
    pb, tb = m.compensate(d1, d2)
    assert np.max(np.abs(pb - p)) <= 0.5 + 0.03  # rounded to 1 Pa; one D1 count ~ 0.02 Pa
    assert np.max(np.abs(tb - t)) <= 0.02  # 0.01 degC steps


@given(st.floats(1_000.0, 130_000.0), st.floats(-40.0, 85.0), st.booleans())
def test_round_trip_property(p: float, t: float, second: bool) -> None:
    d1, d2 = m.counts(p, t, second_order=second)
    assert 0 <= d1 <= m.ADC_MAX and 0 <= d2 <= m.ADC_MAX
    pb, tb = m.compensate(d1, d2, second_order=second)
    assert abs(float(pb) - p) <= 0.53 and abs(float(tb) - t) <= 0.02
    assert float(pb) == float(m.quantise_pressure_pa(p)) or abs(p % 1 - 0.5) < 0.03


def test_noise_and_timing_tables() -> None:
    assert [m.noise_rms_pa(o) for o in m.OSRS] == pytest.approx([6.5, 4.2, 2.7, 1.8, 1.2])
    assert m.conversion_time_s(4096) == pytest.approx(9.04e-3)
    assert m.conversion_time_s(256) == pytest.approx(0.60e-3)
    with pytest.raises(SensorError, match="oversampling ratio 300"):
        m.noise_rms_pa(300)


@pytest.mark.parametrize("osr", m.OSRS)
def test_read_noise_matches_osr(osr: int) -> None:
    rng = np.random.default_rng(1)
    r = m.read(np.full(20_000, 102_000.0), 18.0, osr, rng)
    assert r.pressure_pa.shape == (20_000,)
    assert np.mean(r.pressure_pa) == pytest.approx(102_000.0, abs=0.1)
    # RMS of noise plus the 1 Pa quantisation (variance 1/12)
    expect = np.sqrt(m.noise_rms_pa(osr) ** 2 + 1 / 12)
    assert np.std(r.pressure_pa) == pytest.approx(expect, rel=0.05)
    assert np.all(r.pressure_pa == np.round(r.pressure_pa))


def test_bad_counts_and_values() -> None:
    with pytest.raises(SensorError, match="D1"):
        m.compensate(-1, 8_077_568)
    with pytest.raises(SensorError, match="D2"):
        m.compensate(1, 2**24)
    with pytest.raises(SensorError, match="D1"):
        m.compensate(1.5, 8_077_568)
    with pytest.raises(SensorError, match="finite"):
        m.counts(np.nan, 20.0)


def test_sketch_compensation() -> None:
    # at 20.00 degC (dT = 0) the sketch's double arithmetic is the datasheet's, unfloored
    p, t = m.compensate_sketch(8_560_517, 8_077_568)
    assert float(p) == pytest.approx(101_327.233, abs=1e-3) and float(t) == 20.0
    # at 18 degC both apply the same second order; the sketch only lacks the floors
    d1, d2 = m.counts(101_325.0, 18.0)
    assert float(m.compensate_sketch(d1, d2)[0]) == pytest.approx(
        float(m.compensate(d1, d2)[0]), abs=1.0)
    # below +15 degC the sketch adds the datasheet's below -15 degC term: ~1 % of SENS
    d1, d2 = m.counts(101_325.0, 12.0)
    off_by = float(m.compensate_sketch(d1, d2)[0]) - float(m.compensate(d1, d2)[0])
    assert -2_500.0 < off_by < -1_000.0
