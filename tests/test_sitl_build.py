"""Building the SITL firmware: generated headers, the cache key, a missing compiler."""

from __future__ import annotations

import os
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


def test_the_cli_says_so_in_one_line_and_exits_2(tmp_path):
    env = {**os.environ, build.CXX_ENV: "no-such-c++", build.CACHE_ENV: str(tmp_path)}
    done = subprocess.run([sys.executable, "-m", "ada_ground.cli.main", "params", "list",
                           "--port", "sim://?firmware=sitl&baud=0"], capture_output=True,
                          text=True, env=env, timeout=120, check=False)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and "no C++ compiler found" in done.stderr


def test_a_changed_source_is_built_anew_and_then_loaded_from_the_cache(tmp_path, monkeypatch):
    tree_key = build.build_key(build._compiler())
    copy = tmp_path / "firmware"
    shutil.copytree(build.firmware_source_dir(), copy)
    with (copy / "core" / "control.cpp").open("a") as f:
        f.write("\n// a change\n")
    monkeypatch.setattr(build, "firmware_source_dir", lambda: copy)
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path / "cache"))
    lib = build.library_path.__wrapped__()  # past the session's cached answer
    assert lib.is_file() and lib.parent.parent == tmp_path / "cache"
    assert lib.parent.name != tree_key  # not the tree's build
    mtime = lib.stat().st_mtime_ns
    assert build.library_path.__wrapped__() == lib and lib.stat().st_mtime_ns == mtime
