"""RAM log image (40 Hz samples): hand-checked header, round trips, corruption, fuzz."""

import struct
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from firmware_protocol import DecodeError, EncodeError, ramlog


def test_layout_by_hand() -> None:
    log = ramlog.from_values([0.25, -1.5], [2.0, -57.5], dive_start_ms=1234,
                             param_hash=bytes(range(8)))
    image = ramlog.encode(log)
    assert len(image) == 32 + 2 * 8
    assert image[:4] == b"ADAR" and image[4] == 1 and image[5] == 1
    assert image[6:8] == bytes.fromhex("2000")  # header size 32, little-endian
    assert image[8:12] == bytes.fromhex("a8610000")  # 25 000 us
    assert image[12:16] == bytes.fromhex("02000000")
    assert image[16:20] == bytes.fromhex("d2040000")  # 1234
    assert image[20:28] == bytes(range(8))
    # float32 LE: 0.25 = 0x3E800000, 2.0 = 0x40000000, -1.5 = 0xBFC00000, -57.5 = 0xC2660000
    assert image[32:] == bytes.fromhex("0000803e" "00000040" "0000c0bf" "000066c2")
    crc = zlib.crc32(image[:28] + image[32:])
    assert struct.unpack("<I", image[28:32])[0] == crc


def test_float64_layout_by_hand() -> None:
    log = ramlog.from_values([0.25], [-57.5], layout=2)
    image = ramlog.encode(log)
    assert len(image) == 32 + 16 and image[5] == 2
    # float64 LE: 0.25 = 0x3FD0000000000000, -57.5 = 0xC04CC00000000000
    assert image[32:] == bytes.fromhex("000000000000d03f" "0000000000c04cc0")
    z = np.array([0.1234567891234, 0.3])  # not representable in float32
    back = ramlog.decode(ramlog.encode(ramlog.from_values(z, z, layout=2)))
    assert back.layout == 2 and back.samples.dtype == np.float64
    assert ramlog.to_frame(back)["z_m"].tolist() == z.tolist()
    assert len(ramlog.encode(ramlog.from_values(np.zeros(2560), np.zeros(2560), layout=2))
               ) == 32 + 16 * 2560
    with pytest.raises(EncodeError, match="layout"):
        ramlog.from_values([0], [0], layout=3)


def test_firmware_size_and_frame() -> None:
    z = np.linspace(0.0, 0.3, ramlog.FIRMWARE_RECORDS)
    log = ramlog.from_values(z, np.zeros_like(z))
    back = ramlog.decode(ramlog.encode(log))
    assert back == log and back.n_records == 2560
    frame = ramlog.to_frame(back)
    assert list(frame.columns) == ["t_s", "z_m", "gamma_deg"]
    assert frame["t_s"].iloc[-1] == pytest.approx(2559 * 0.025)
    assert np.allclose(frame["z_m"], z, atol=1e-7)


def test_every_flipped_byte_is_detected() -> None:
    image = bytearray(ramlog.encode(ramlog.from_values([0.1, 0.2, 0.3], [1.0, 2.0, 3.0])))
    for i in range(len(image)):
        bad = bytearray(image)
        bad[i] ^= 0x10
        with pytest.raises(DecodeError):
            ramlog.decode(bytes(bad))


@pytest.mark.parametrize("mutate,needle", [
    (lambda b: b[:31], "truncated"),
    (lambda b: b"\xff" * len(b), "erased"),
    (lambda b: b"XXXX" + b[4:], "bad magic"),
    (lambda b: b[:4] + b"\x07" + b[5:], "version 7"),
    (lambda b: b + b"\0", "image is 41 bytes"),
    (lambda b: b[:12] + struct.pack("<I", 2**32 - 1) + b[16:], "exceeds"),
])
def test_bad_images(mutate, needle: str) -> None:
    image = ramlog.encode(ramlog.from_values([0.1], [1.0]))
    with pytest.raises(DecodeError, match=needle):
        ramlog.decode(mutate(image))


def test_encode_errors() -> None:
    with pytest.raises(EncodeError, match="overflow"):
        ramlog.from_values([1e39], [0])
    with pytest.raises(EncodeError, match="param_hash"):
        ramlog.from_values([0], [0], param_hash=b"short")
    with pytest.raises(EncodeError, match="period_us"):
        ramlog.from_values([0], [0], period_us=0)


@given(st.sampled_from([(1, np.float32), (2, np.float64)]).flatmap(
           lambda lt: st.tuples(st.just(lt[0]), hnp.arrays(
               lt[1], st.tuples(st.integers(0, 300), st.just(2))))),
       st.integers(1, 2**32 - 1), st.integers(0, 2**32 - 1), st.binary(min_size=8, max_size=8))
def test_round_trip_bit_exact(layout_samples, period_us, start_ms, phash) -> None:
    layout, samples = layout_samples
    log = ramlog.RamLog(samples, period_us, start_ms, phash, layout)
    image = ramlog.encode(log)
    assert ramlog.decode(image) == log
    assert ramlog.encode(ramlog.decode(image)) == image


@settings(max_examples=3000, deadline=None)
@given(st.one_of(st.binary(max_size=200),
                 st.binary(max_size=200).map(lambda b: b"ADAR\x01\x01\x20\x00" + b)))
def test_fuzz_decode_raises_only_decode_error(data: bytes) -> None:
    try:
        ramlog.decode(data)
    except DecodeError:
        pass
