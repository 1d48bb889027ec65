"""Building the SITL firmware: generated headers, the cache key, a missing compiler."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from ada_ground.errors import AdaGroundError
from ada_ground.sitl import build, generate
from firmware_protocol.params import PARAMS


def test_sources_are_found_and_the_library_is_built_once(tmp_path):
    root = build.firmware_source_dir()
    assert (root / "hal" / "hal.h").is_file() and (root / "core" / "firmware.h").is_file()
    lib = build.library_path()
    assert lib.is_file() and lib.parent.name == build.build_key(build._compiler())
    assert build.library_path() == lib  # cached for the session


def test_a_changed_source_is_a_new_key(tmp_path, monkeypatch):
    copy = tmp_path / "firmware"
    shutil.copytree(build.firmware_source_dir(), copy)
    cxx = build._compiler()
    monkeypatch.setattr(build, "firmware_source_dir", lambda: copy)
    before = build.build_key(cxx)
    assert build.build_key(cxx) == before  # stable
    with (copy / "core" / "control.cpp").open("a") as f:
        f.write("\n// a change\n")
    assert build.build_key(cxx) != before


def test_a_missing_compiler_is_one_clear_line(monkeypatch):
    monkeypatch.setenv(build.CXX_ENV, "no-such-c++")
    with pytest.raises(build.BuildError) as err:
        build._compiler()
    msg = str(err.value)
    assert isinstance(err.value, AdaGroundError)
    assert "\n" not in msg and "no-such-c++" in msg and "g++" in msg


def test_generated_headers_come_from_the_table_and_mavgen(tmp_path):
    done = subprocess.run([sys.executable, "-m", "ada_ground.sitl.generate", str(tmp_path)],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    facts = (tmp_path / generate.FACTS_HEADER).read_text()
    assert f"constexpr int N_PARAMS = {len(PARAMS)};" in facts
    for p in PARAMS:
        assert f'{{"{p.name}", ' in facts
    assert (tmp_path / "mavlink" / "common" / "mavlink.h").is_file()
    assert (tmp_path / "mavlink" / "mavlink_sha256.h").is_file()
