"""Bytes from outside never crash the firmware: the core's libFuzzer targets under
AddressSanitizer and UndefinedBehaviorSanitizer, a short run (the long one: make fuzz)."""

from __future__ import annotations

import struct
import subprocess

import pytest

from ada_ground.sitl.fuzzbuild import FUZZ_TARGETS, run_fuzzer
from tests._arm import require_tools


@pytest.mark.parametrize("target", FUZZ_TARGETS)
def test_a_short_fuzz_run_finds_nothing(target, tmp_path):
    """Each target from its seed corpus (real frames by pymavlink, real log images by the
    simulated agent) for 20 s: no crash, no sanitizer report, no leak, no timeout."""
    require_tools("clang++")
    r = run_fuzzer(target, tmp_path, max_time_s=20)
    assert not r.crashed, f"{r.artifact}\n{r.tail}"
    assert r.runs > 1000


def test_a_stored_integer_parameter_beyond_any_integer_is_refused_without_undefined_behaviour(
        tmp_path):
    """Finding FW1 of `make fuzz` (docs/reliability.md): a persistent slot whose CRC is
    right but whose INT32 parameters are 1e10 (CTRL_KIND) and -2.4e37 (SENS_OSR) made
    param_check convert them to int64 and int32: undefined, caught by UBSan. The
    fuzz_memory input, built here: flags 0x02 (seal both slots), erased EEPROM, slot 0
    holding the 28 values, slot 1 zeros."""
    require_tools("clang++")
    from ada_ground.sitl.fuzzbuild import build_fuzzer
    from firmware_protocol.params import PARAMS, defaults

    values = defaults()
    values["CTRL_KIND"], values["SENS_OSR"] = 1e10, -2.4e37
    payload = bytes([len(PARAMS)]) + b"".join(
        struct.pack("<f", values[p.name]) for p in PARAMS)  # in table order
    slot0 = (b"ADAS" + struct.pack("<IH", 1, len(payload)) + payload).ljust(512, b"\0")
    case = tmp_path / "fw1.bin"
    case.write_bytes(b"\x02" + b"\xff" * 2048 + slot0 + b"\0" * 512)
    done = subprocess.run([str(build_fuzzer("fuzz_memory")), str(case)], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0 and "runtime error" not in done.stderr, done.stderr[-2000:]
