"""The loop-cost method (bench/bench_firmware_loop.py): a session of the SITL firmware,
recorded through the ground's link core, played again into the host build and into the
ARM build on the emulated Cortex-M4. The players prove they took the recorded path (every
byte the firmware sent, by CRC-32, and its final state), so the instructions they count
are those of the session. Counts under QEMU's icount are instructions, not timings."""

from __future__ import annotations

import struct
import subprocess

import pytest

from ada_ground.sitl.armbuild import CPU_FLAGS
from ada_ground.sitl.loopcost import count_arm, host_player
from ada_ground.sitl.looptrace import WIRE_BYTES_PER_LOOP, Trace, record, scenario
from firmware_protocol.dive import DiveState
from tests._arm import require_tools

TEENSY_CYCLES_PER_PERIOD = 0.025 * 72e6


@pytest.fixture(scope="module")
def trace() -> Trace:
    return record(scenario("short dive", {"DIVE_DURATION": 2.0}))


def _with_count_changed(data: bytes, period: int) -> bytes:
    """The trace with the D1 count of loop ``period`` raised by 20 000 (a few cm of
    water; events as in replay.h)."""
    out = bytearray(data)
    i = 12 + struct.unpack_from("<I", data, 8)[0]
    loops = 0
    while out[i] != ord("Z"):
        op = chr(out[i])
        if op == "W":
            i += 3 + struct.unpack_from("<H", out, i + 1)[0]
        elif op == "S":
            if loops == period:
                struct.pack_into("<I", out, i + 1, struct.unpack_from("<I", out, i + 1)[0] + 20_000)
            loops += 1
            i += 9
        else:
            i += 3 if op == "R" else 1
    return bytes(out)


def test_the_recorded_session_dives_and_downloads_at_the_wire_rate(trace):
    states = set(trace.states)
    assert {DiveState.ARMED, DiveState.DIVING, DiveState.SURFACED} <= states
    assert any(trace.transfer) and max(trace.bytes_out) == WIRE_BYTES_PER_LOOP == 288
    assert trace.loops == len(trace.states)


def test_the_host_build_replays_the_session_byte_for_byte(trace, tmp_path):
    """Natively (as under callgrind): the same bytes and end state; one sensor count
    changed in mid-dive and the firmware no longer sends what was recorded."""
    good = tmp_path / "good.trace"
    good.write_bytes(trace.data)
    done = subprocess.run([str(host_player()), str(good)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"ok=1 periods={len(trace.states)} loops={trace.loops}" in done.stdout
    dive_start = trace.states.index(DiveState.DIVING)
    bad = tmp_path / "bad.trace"
    bad.write_bytes(_with_count_changed(trace.data, dive_start + 10))
    done = subprocess.run([str(host_player()), str(bad)], capture_output=True, text=True)
    assert done.returncode == 1 and "did not end as recorded" in done.stdout


def test_the_arm_build_sends_the_host_builds_bytes_within_the_teensy_budget(trace, tmp_path):
    """The Cortex-M4 build (soft float, newlib's libm) on QEMU: every byte of the
    session as the x86-64 build sent it, and no 25 ms period above half of 72 MHz's
    cycles in instructions (bench/bench_firmware_loop.py has the figures)."""
    require_tools("arm-none-eabi-gcc", "qemu-system-arm")
    counts = count_arm(trace, tmp_path)  # ReplayError if any byte or the end differs
    assert len(counts.per_period) == len(trace.states)
    assert min(counts.per_period) > 0
    assert max(counts.per_period) < 0.5 * TEENSY_CYCLES_PER_PERIOD


def test_the_arm_build_with_teensyduinos_own_flags_sends_the_same_bytes(tmp_path):
    """As the Teensy is really built (boards.txt: -fsingle-precision-constant), a 3 s
    sine dive: the same bytes as the host build. (It did not, until the core's and the
    facts header's constants were written so that the flag changes nothing: M_PI, the
    parameter ranges, the SITL's hex doubles had become floats.)"""
    require_tools("arm-none-eabi-gcc", "qemu-system-arm")
    sine = record(scenario("sine dive", {"DIVE_DURATION": 3.0, "PROF_KIND": 1}))
    count_arm(sine, tmp_path, cpu_flags=CPU_FLAGS)
