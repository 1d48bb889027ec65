"""Log folder: meta schema, write/read round trip, sha256 checks, atomic writes, sniffing."""

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ada_ground import logfolder as alf
from ada_ground.errors import (
    LogFolderCorruptError,
    LogFolderError,
    LogFolderExistsError,
    LogFolderIncompleteError,
)
from firmware_protocol import DecodeError, ParamError, ProtocolError, eeprom_v1, images, ramlog
from firmware_protocol import logfolder as lf
from firmware_protocol.params import defaults


def _meta(**over) -> dict:
    kw = dict(source="sim", personality="ada-affl-2017", controller="fl", params=defaults(),
              plan={"profile": "hold"}, seed=7, firmware="ada-ground-sim 0.1.0")
    kw.update(over)
    return lf.build_meta(**kw)


def _content() -> tuple[dict, dict]:
    v1log = eeprom_v1.from_values(np.linspace(0, 0.25, 128), np.zeros(128), np.ones(128),
                                  np.full(128, 2.0))
    ram = ramlog.from_values(np.linspace(0, 0.25, 2560), np.zeros(2560))
    images = {lf.EEPROM_BIN: eeprom_v1.encode(v1log), lf.RAM_BIN: ramlog.encode(ram)}
    frames = {lf.RECORDS_2HZ: eeprom_v1.to_frame(v1log), lf.SAMPLES_40HZ: ramlog.to_frame(ram),
              lf.TRUTH: pd.DataFrame({"t_s": [0.0, 0.025], "z_true_m": [0.0, 0.001]})}
    return images, frames


def test_log_ids_and_names() -> None:
    assert lf.LOG_IDS == {1: "eeprom.bin", 2: "ram.bin"}
    assert lf.META == "meta.json"


def test_build_meta_has_required_keys() -> None:
    meta = _meta(download={"retries": 0})
    for key in lf.REQUIRED_KEYS:
        assert key in meta
    assert meta["download"] == {"retries": 0}
    with pytest.raises(ParamError, match="NOPE"):
        _meta(params={"NOPE": 1.0})


@pytest.mark.parametrize("key,value,needle", [
    ("source", "cloud", "'source'"),
    ("personality", "x", "'personality'"),
    ("controller", "pid", "'controller'"),
    ("params", {"A": float("nan")}, "'params'"),
    ("params", [], "'params'"),
    ("plan", "hold", "'plan'"),
    ("seed", 1.5, "'seed'"),
    ("seed", True, "'seed'"),
    ("firmware", "", "'firmware'"),
    ("files", {"../etc/passwd": "0" * 64}, "not a log folder file"),
    ("files", {"eeprom.bin": "XYZ"}, "sha256"),
    ("schema", 2, "'schema'"),
])
def test_validate_meta_names_bad_key(key: str, value, needle: str) -> None:
    meta = _meta()
    meta[key] = value
    with pytest.raises(ProtocolError, match=needle):
        lf.validate_meta(meta)


@pytest.mark.parametrize("key", lf.REQUIRED_KEYS)
def test_validate_meta_names_missing_key(key: str) -> None:
    meta = _meta()
    del meta[key]
    with pytest.raises(ProtocolError, match=f"'{key}': missing"):
        lf.validate_meta(meta)


def test_load_meta_bad_json() -> None:
    with pytest.raises(DecodeError, match="not JSON"):
        lf.load_meta(b"{")
    with pytest.raises(DecodeError, match="UTF-8"):
        lf.load_meta(b"\xff\xfe")
    with pytest.raises(ProtocolError, match="expected an object"):
        lf.load_meta(b"[]")


def test_write_read_round_trip(tmp_path: Path) -> None:
    images, frames = _content()
    out = alf.write_log_folder(tmp_path / "dive", images, frames, _meta())
    assert sorted(p.name for p in out.iterdir()) == sorted([*images, *frames, "meta.json"])
    folder = alf.read_log_folder(out)
    assert dict(folder.images) == images
    for name, frame in frames.items():
        pd.testing.assert_frame_equal(folder.frames[name], frame)
    assert folder.meta["files"][lf.EEPROM_BIN] == lf.sha256_hex(images[lf.EEPROM_BIN])
    assert set(folder.meta["files"]) == set(images) | set(frames)
    assert folder.truth is not None and folder.records_2hz is not None
    # the pure path gives the same answer (what analysis uses)
    blobs = {n: (out / n).read_bytes() for n in folder.meta["files"]}
    meta, fr, im = lf.decode_folder((out / "meta.json").read_bytes(), blobs)
    assert im == images and meta == dict(folder.meta)


def test_sha256_mismatch_names_file(tmp_path: Path) -> None:
    images, frames = _content()
    out = alf.write_log_folder(tmp_path, images, frames, _meta())
    raw = bytearray((out / "ram.bin").read_bytes())
    raw[100] ^= 1
    (out / "ram.bin").write_bytes(bytes(raw))
    with pytest.raises(LogFolderCorruptError, match="ram.bin: sha256"):
        alf.read_log_folder(out)
    (out / "ram.bin").unlink()
    with pytest.raises(LogFolderCorruptError, match="ram.bin: listed in meta.json but missing"):
        alf.read_log_folder(out)


def test_incomplete_and_bad_folders(tmp_path: Path) -> None:
    with pytest.raises(LogFolderIncompleteError, match="no meta.json"):
        alf.read_log_folder(tmp_path)
    with pytest.raises(LogFolderError, match="not a directory"):
        alf.read_log_folder(tmp_path / "nope")
    (tmp_path / "meta.json").write_text(json.dumps({"source": "sim"}))
    with pytest.raises(LogFolderCorruptError, match="'personality': missing"):
        alf.read_log_folder(tmp_path)


def test_refuses_overwrite_unless_told(tmp_path: Path) -> None:
    images, frames = _content()
    alf.write_log_folder(tmp_path, images, frames, _meta())
    with pytest.raises(LogFolderExistsError, match="overwrite"):
        alf.write_log_folder(tmp_path, images, frames, _meta())
    # overwrite with fewer files: stale ram.bin and truth.parquet go away
    alf.write_log_folder(tmp_path, {lf.EEPROM_BIN: images[lf.EEPROM_BIN]},
                         {lf.RECORDS_2HZ: frames[lf.RECORDS_2HZ]}, _meta(seed=8),
                         overwrite=True)
    folder = alf.read_log_folder(tmp_path)
    assert folder.meta["seed"] == 8 and set(folder.images) == {lf.EEPROM_BIN}
    assert not (tmp_path / "ram.bin").exists() and not (tmp_path / "truth.parquet").exists()


def test_bad_input_writes_nothing(tmp_path: Path) -> None:
    images, frames = _content()
    out = tmp_path / "dive"
    with pytest.raises(LogFolderError, match="missing columns z_m"):
        alf.write_log_folder(out, images, {lf.SAMPLES_40HZ: pd.DataFrame({"t_s": [0.0]})},
                             _meta())
    with pytest.raises(LogFolderError, match="not an image file"):
        alf.write_log_folder(out, {"x.bin": b""}, frames, _meta())
    bad = _meta()
    bad["source"] = "moon"
    with pytest.raises(LogFolderError, match="'source'"):
        alf.write_log_folder(out, images, frames, bad)
    assert not out.exists()


@pytest.mark.parametrize("fail_at", [0, 2, 5])
def test_failure_leaves_no_final_name_file(tmp_path: Path, monkeypatch, fail_at: int) -> None:
    images, frames = _content()
    real_replace = os.replace
    calls = []

    def flaky_replace(src, dst):
        calls.append(dst)
        if len(calls) > fail_at:
            raise OSError(28, "No space left on device")
        real_replace(src, dst)

    monkeypatch.setattr(alf.os, "replace", flaky_replace)
    with pytest.raises(LogFolderError, match="No space left"):
        alf.write_log_folder(tmp_path, images, frames, _meta())
    names = sorted(p.name for p in tmp_path.iterdir())
    assert not any(".tmp-" in n for n in names)  # temporaries are cleaned up
    assert "meta.json" not in names  # the folder does not claim to be complete
    assert len(names) == fail_at  # only files whose rename finished are there
    with pytest.raises(LogFolderIncompleteError):
        alf.read_log_folder(tmp_path)
    monkeypatch.setattr(alf.os, "replace", real_replace)
    alf.write_log_folder(tmp_path, images, frames, _meta())  # a rerun finishes cleanly
    assert alf.read_log_folder(tmp_path).images == images


def test_leftovers_of_a_killed_writer_are_cleaned(tmp_path: Path) -> None:
    images, frames = _content()
    (tmp_path / "eeprom.bin.tmp-99999").write_bytes(b"half")
    (tmp_path / "meta.json.tmp-4242").write_bytes(b"{")
    (tmp_path / "state.json.tmp-1").write_bytes(b"not ours")
    alf.write_log_folder(tmp_path, images, frames, _meta())
    names = {p.name for p in tmp_path.iterdir()}
    assert "eeprom.bin.tmp-99999" not in names and "meta.json.tmp-4242" not in names
    assert "state.json.tmp-1" in names
    assert alf.read_log_folder(tmp_path).images == images


def test_crash_mid_write_leaves_only_temporaries(tmp_path: Path, monkeypatch) -> None:
    images, frames = _content()

    def crash(fd):
        raise KeyboardInterrupt  # like being killed between write and rename

    monkeypatch.setattr(alf.os, "fsync", crash)
    with pytest.raises(KeyboardInterrupt):
        alf.write_log_folder(tmp_path, images, frames, _meta())
    assert [p.name for p in tmp_path.iterdir()] == []


def test_sniff() -> None:
    blobs, _ = _content()
    assert images.sniff(blobs[lf.EEPROM_BIN]) == "v1"
    assert images.sniff(b"\xff" * 2048) == "v1"
    assert images.sniff(blobs[lf.RAM_BIN]) == "ram"
    assert images.sniff(b"dummy\r\n0.100000, 2.000000\n") == "text"
    with pytest.raises(DecodeError, match="no known log format"):
        images.sniff(b"\x00\x01" * 10)


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=12), kids,
                                                              max_size=5),
    max_leaves=10)


def _meta_like(extra: dict) -> bytes:
    meta = _meta()
    meta.update(extra)
    return json.dumps(meta).encode()


@settings(max_examples=1000, deadline=None)
@given(st.one_of(
    st.binary(max_size=300),
    json_values.map(lambda v: json.dumps(v).encode()),
    st.dictionaries(st.sampled_from([*lf.REQUIRED_KEYS, "schema", "download"]), json_values,
                    max_size=4).map(_meta_like),
    st.sampled_from([b"[" * 5000, b"1" * 5000, b"\xef\xbb\xbf{}"]),
))
def test_fuzz_load_meta_raises_only_protocol_errors(data: bytes) -> None:
    try:
        lf.load_meta(data)
    except ProtocolError:
        pass


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=400).map(lambda b: b"PAR1" + b + b"PAR1") | st.binary(max_size=200))
def test_fuzz_parquet_bytes_raise_only_decode_error(data: bytes) -> None:
    with pytest.raises(DecodeError):
        lf.frame_from_parquet(lf.RECORDS_2HZ, data)
