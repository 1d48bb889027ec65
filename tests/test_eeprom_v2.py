"""EEPROM v2 (ours): hand-checked layout, capacity, round trips, CRC, header checks, fuzz."""

import struct
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from firmware_protocol import DecodeError, EncodeError
from firmware_protocol import eeprom_v2 as v2
from firmware_protocol._layout import param_hash
from firmware_protocol.params import defaults


def _recrc(image: bytes) -> bytes:
    b = bytearray(image)
    struct.pack_into("<I", b, 60, zlib.crc32(bytes(b[:60]) + bytes(b[64:])))
    return bytes(b)


def test_capacity_at_least_v1() -> None:
    assert v2.HEADER_SIZE == 64
    assert v2.capacity(1) == 165 and v2.capacity(2) == 248
    assert min(v2.capacity(k) for k in v2.LAYOUTS) >= 128


def test_layout_by_hand() -> None:
    log = v2.from_values([0.25], [-0.01], [57.5], [-57.5], [np.nan], [0.001],
                         dive_start_unix_s=1_700_000_000, dive_start_ms=5000,
                         controller=1, profile=0)
    image = v2.encode(log)
    assert len(image) == 2048
    assert image[0:4] == b"ADA2" and image[4] == 2 and image[5] == 1
    assert image[6:8] == bytes.fromhex("4000")  # header 64
    assert image[8:10] == bytes.fromhex("f401")  # 500 ms
    assert image[10:12] == bytes.fromhex("0100")  # one record
    assert image[12:16] == (1_700_000_000).to_bytes(4, "little")
    assert image[16:20] == bytes.fromhex("88130000")  # 5000
    assert image[20:28] == b"\0" * 8
    # LSBs as m * 10**e: 1e-4, 2e-5, 2e-3, 2e-3, 1e-4, 2e-5
    assert image[28:40] == bytes.fromhex("0100" "0200" "0200" "0200" "0100" "0200")
    assert image[40:46] == bytes([0xFC, 0xFB, 0xFD, 0xFD, 0xFC, 0xFB])  # -4 -5 -3 -3 -4 -5
    assert image[46:48] == bytes.fromhex("0100")
    assert image[48:60] == b"\0" * 12
    # 0.25/1e-4 = 2500 = 0x09C4; -0.01/2e-5 = -500 = 0xFE0C; 57.5/2e-3 = 28750 = 0x704E;
    # -28750 = 0x8FB2; NaN = -32768 = 0x8000; 0.001/2e-5 = 50 = 0x0032 (all little-endian)
    assert image[64:76] == bytes.fromhex("c409" "0cfe" "4e70" "b28f" "0080" "3200")
    assert image[76:] == b"\0" * (2048 - 76)
    assert struct.unpack("<I", image[60:64])[0] == zlib.crc32(image[:60] + image[64:])
    frame = v2.to_frame(v2.decode(image))
    assert list(frame.columns) == ["t_s", "z_m", "zdot_m_s", "alpha_cmd_deg", "gamma_deg",
                                   "sigma_m_s2", "d_hat_n_s"]
    assert frame["z_m"].iloc[0] == 0.25 and frame["alpha_cmd_deg"].iloc[0] == 57.5
    assert np.isnan(frame["sigma_m_s2"].iloc[0])


def test_layout_2_without_sigma_and_dhat() -> None:
    n = 248
    log = v2.from_values(np.linspace(0, 0.3, n), np.zeros(n), np.zeros(n), np.ones(n))
    back = v2.decode(v2.encode(log))
    assert back == log and back.layout == 2 and back.n_records == n
    assert list(v2.to_frame(back).columns) == ["t_s", "z_m", "zdot_m_s", "alpha_cmd_deg",
                                               "gamma_deg"]
    assert v2.to_frame(back)["t_s"].iloc[-1] == pytest.approx(247 * 0.5)


def test_param_hash_in_header() -> None:
    p = defaults()
    log = v2.from_values([0.1], [0], [0], [0], params=p)
    assert log.param_hash == param_hash(p) == v2.decode(v2.encode(log)).param_hash
    p2 = dict(p, CTRL_LAMBDA=0.9)
    assert param_hash(p2) != param_hash(p)
    assert param_hash(dict(reversed(list(p.items())))) == param_hash(p)  # order-free


def test_every_flipped_byte_is_detected() -> None:
    image = v2.encode(v2.from_values([0.1, 0.2], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0]))
    for i in range(len(image)):
        bad = bytearray(image)
        bad[i] ^= 0x04
        with pytest.raises(DecodeError):
            v2.decode(bytes(bad))


GOOD = v2.encode(v2.from_values([0.1], [0], [0], [0], [0], [0]))


@pytest.mark.parametrize("image,offset,needle", [
    (GOOD[:-1], 2047, "image is 2047 bytes"),
    (b"\xff" * 2048, 0, "erased"),
    (b"ADA1" + GOOD[4:], 0, "bad magic"),
    (GOOD[:4] + b"\x03" + GOOD[5:], 4, "version 3"),
    (GOOD[:100] + b"\x01" + GOOD[101:], 60, "CRC-32 mismatch"),
    (_recrc(GOOD[:5] + b"\x09" + GOOD[6:]), 5, "layout 9"),
    (_recrc(GOOD[:6] + b"\x41\x00" + GOOD[8:]), 6, "header size 65"),
    (_recrc(GOOD[:8] + b"\0\0" + GOOD[10:]), 8, "period is 0"),
    (_recrc(GOOD[:10] + b"\xa6\x00" + GOOD[12:]), 10, "166 exceeds capacity 165"),
    (_recrc(GOOD[:30] + b"\0\0" + GOOD[32:]), 30, "mantissa of zdot_m_s is 0"),
])
def test_bad_images_name_offset(image: bytes, offset: int, needle: str) -> None:
    with pytest.raises(DecodeError, match=needle) as info:
        v2.decode(image)
    assert info.value.offset == offset and info.value.fmt == "eeprom-v2"


def test_encode_range_and_clip() -> None:
    with pytest.raises(EncodeError, match=r"z_m = 4.0 is outside \+-3.2767"):
        v2.from_values([4.0], [0], [0], [0])
    log = v2.from_values([4.0, -4.0], [0, 0], [0, 0], [0, 0], clip=True)
    assert log.counts[:, 0].tolist() == [32767, -32767]
    wide = v2.from_values([4.0], [0], [0], [0], scales={"z_m": 1e-3})
    assert v2.to_frame(v2.decode(v2.encode(wide)))["z_m"].iloc[0] == pytest.approx(4.0)
    with pytest.raises(EncodeError, match="at most 165"):
        v2.from_values(*(np.zeros(166),) * 5)
    for bad in (0.0, -1.0, float("nan"), 1 / 3, (0, 1), "x"):
        with pytest.raises(EncodeError, match="scale"):
            v2.from_values([0], [0], [0], [0], scales={"z_m": bad})
    assert v2.to_scale(0.0015) == (15, -4) and v2.to_scale(1e-4) == (1, -4)
    with pytest.raises(EncodeError, match="controller"):
        v2.from_values([0], [0], [0], [0], controller=256)


def test_from_frame_uses_extra_columns() -> None:
    log = v2.from_values([0.1, 0.2], [0.01, 0], [1, 2], [3, 4], [0.5, 0.6], [0.01, 0.02])
    frame = v2.to_frame(log)
    assert v2.from_frame(frame) == log
    assert v2.from_frame(frame.drop(columns=["sigma_m_s2", "d_hat_n_s"])).layout == 2


@st.composite
def logs(draw) -> v2.V2Log:
    layout = draw(st.sampled_from(sorted(v2.LAYOUTS)))
    k = len(v2.LAYOUTS[layout])
    counts = draw(hnp.arrays(np.int16, st.tuples(st.integers(0, v2.capacity(layout)),
                                                 st.just(k))))
    scales = draw(st.lists(st.tuples(st.integers(1, 65535), st.integers(-128, 127)),
                           min_size=k, max_size=k))
    return v2.V2Log(layout, counts, tuple(scales), draw(st.integers(1, 65535)),
                    draw(st.integers(0, 2**32 - 1)), draw(st.integers(0, 2**32 - 1)),
                    draw(st.binary(min_size=8, max_size=8)), draw(st.integers(0, 255)),
                    draw(st.integers(0, 255)))


@given(logs())
def test_round_trip_exact(log: v2.V2Log) -> None:
    image = v2.encode(log)
    assert len(image) == 2048
    assert v2.decode(image) == log
    assert v2.encode(v2.decode(image)) == image


@given(hnp.arrays(np.float64, st.tuples(st.integers(1, 165), st.just(6)),
                  elements=st.floats(-0.6, 0.6)))
def test_values_round_trip_within_half_lsb(values: np.ndarray) -> None:
    back = v2.decode(v2.encode(v2.from_values(*values.T))).values()
    lsb = np.array([v2.DEFAULT_SCALES[f] for f in v2.ALL_FIELDS])
    assert np.all(np.abs(back - values) <= lsb / 2 * (1 + 1e-6))


header_fuzz = st.binary(min_size=60, max_size=60).map(
    lambda h: _recrc(b"ADA2\x02" + h[5:] + b"\0" * 4 + GOOD[64:]))


@settings(max_examples=3000, deadline=None)
@given(st.one_of(st.binary(max_size=2100), st.binary(min_size=2048, max_size=2048),
                 header_fuzz))
def test_fuzz_decode_raises_only_decode_error(data: bytes) -> None:
    try:
        log = v2.decode(data)
    except DecodeError:
        return
    v2.to_frame(log)
