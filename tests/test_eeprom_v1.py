"""EEPROM v1 (the published firmware's image): hand-written golden bytes, round trips, fuzz."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from firmware_protocol import DecodeError, EncodeError
from firmware_protocol import eeprom_v1 as v1

# Computed by hand from the spec: value * 10000, truncated toward zero, int32 big-endian.
#   0.25 -> 2500 = 0x000009C4        -0.0123 -> -123 = 2**32 - 123 = 0xFFFFFF85
#   57.5 -> 575000 = 0x0008C618      -57.5 -> -575000 = 0xFFF739E8
REC0 = bytes.fromhex("000009c4" "ffffff85" "0008c618" "fff739e8")
#   1.23456 -> 12345.6 -> 12345 = 0x00003039    -0.00019 -> -1.9 -> -1 = 0xFFFFFFFF
#   12.34567 -> 123456.7 -> 123456 = 0x0001E240  -0.01171875 -> -117.1875 -> -117 = 0xFFFFFF8B
REC1 = bytes.fromhex("00003039" "ffffffff" "0001e240" "ffffff8b")
VALUES0 = (0.25, -0.0123, 57.5, -57.5)
VALUES1 = (1.23456, -0.00019, 12.34567, -0.01171875)


def test_golden_records_encode() -> None:
    log = v1.from_values(*zip(VALUES0, VALUES1, strict=True))
    image = v1.encode(log)
    assert len(image) == 2048
    assert image[:16] == REC0
    assert image[16:32] == REC1
    assert image[32:] == b"\xff" * (2048 - 32)


def test_golden_records_decode() -> None:
    log = v1.decode(REC0 + REC1 + b"\xff" * 2016)
    assert log.n_records == 2 and not log.complete
    assert log.counts.tolist() == [[2500, -123, 575000, -575000], [12345, -1, 123456, -117]]
    frame = v1.to_frame(log)
    assert list(frame.columns) == ["t_s", "z_m", "zdot_m_s", "alpha_cmd_deg", "gamma_deg"]
    assert frame["t_s"].tolist() == [0.0, 0.5]
    late = v1.to_frame(log, t0_s=v1.FIRST_RECORD_T_S)  # the sketch: record i is loop 20 i + 19
    assert late["t_s"].tolist() == pytest.approx([0.475, 0.975])
    assert frame["z_m"].tolist() == [0.25, 1.2345]
    assert frame["gamma_deg"].tolist() == [-57.5, -0.0117]


def test_truncation_is_toward_zero() -> None:
    assert v1.truncate([0.00019, -0.00019, 0.99999, -0.99999]).tolist() == [1, -1, 9999, -9999]


def test_full_image_and_erased_tail() -> None:
    full = (REC0 + REC1) * 64
    assert v1.decode(full).n_records == 128 and v1.decode(full).complete
    assert v1.decode(b"\xff" * 2048).n_records == 0  # fresh EEPROM
    # an erased record in the middle followed by data is kept as data (-1 counts)
    mid = REC0 + b"\xff" * 16 + REC1 + b"\xff" * (2048 - 48)
    log = v1.decode(mid)
    assert log.n_records == 3 and log.counts[1].tolist() == [-1, -1, -1, -1]
    # a torn last record (write interrupted inside it) is kept: 0xFF bytes are valid data
    torn = REC0 + REC1[:6] + b"\xff" * (2048 - 22)
    assert v1.decode(torn).n_records == 2


@pytest.mark.parametrize("n", [0, 1, 2047, 2049, 4096])
def test_wrong_length_names_length(n: int) -> None:
    with pytest.raises(DecodeError, match=f"image is {n} bytes, expected 2048") as info:
        v1.decode(b"\0" * n)
    assert info.value.fmt == "eeprom-v1"


def test_encode_refuses_bad_values() -> None:
    with pytest.raises(EncodeError, match="finite"):
        v1.from_values([np.nan], [0], [0], [0])
    with pytest.raises(EncodeError, match="within"):
        v1.from_values([300000.0], [0], [0], [0])
    with pytest.raises(EncodeError, match="at most 128"):
        v1.from_values(*(np.zeros(129),) * 4)
    with pytest.raises(EncodeError, match="1 values, expected 2"):
        v1.from_values([0, 1], [0], [0], [0])
    with pytest.raises(EncodeError, match="read back as erased"):
        v1.encode(v1.V1Log(np.full((3, 4), -1)))


def test_from_frame_matches_from_values() -> None:
    frame = v1.to_frame(v1.decode(REC0 + REC1 + b"\xff" * 2016))
    assert v1.from_frame(frame) == v1.from_values(*(frame[c] for c in v1.FIELDS))
    with pytest.raises(EncodeError, match="lacks columns"):
        v1.from_frame(frame.drop(columns=["gamma_deg"]))


def _not_erased_tail(c: np.ndarray) -> bool:
    return c.shape[0] == 0 or not np.all(c[-1] == -1)


counts_st = hnp.arrays(np.int32, st.tuples(st.integers(0, 128), st.just(4)),
                       elements=st.integers(-(2**31), 2**31 - 1)).filter(_not_erased_tail)


@given(counts_st)
def test_counts_round_trip(counts: np.ndarray) -> None:
    log = v1.V1Log(counts)
    image = v1.encode(log)
    assert len(image) == 2048
    assert v1.decode(image) == log
    assert image == v1.encode(v1.decode(image))


@given(hnp.arrays(np.float64, st.tuples(st.integers(1, 128), st.just(4)),
                  elements=st.floats(-2e5, 2e5, allow_nan=False)))
def test_values_round_trip_within_truncation(values: np.ndarray) -> None:
    values[:, 3] = np.abs(values[:, 3]) + 1.0  # gamma never truncates to -1: keep tail written
    log = v1.from_values(*values.T)
    back = v1.decode(v1.encode(log)).values()
    assert np.all(np.abs(back) <= np.abs(values) + 1e-12)
    assert np.all(np.abs(values - back) < 1e-4 * (1 + 1e-9) + np.abs(values) * 1e-15)


@settings(max_examples=3000, deadline=None)
@given(st.one_of(st.binary(max_size=4100), st.binary(min_size=2048, max_size=2048)))
def test_fuzz_decode_raises_only_decode_error(data: bytes) -> None:
    try:
        log = v1.decode(data)
    except DecodeError:
        return
    assert 0 <= log.n_records <= 128
    v1.to_frame(log)
