"""ADA's firmware on an emulated Cortex-M4: QEMU's mps2-an386 with its UART on TCP."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from ada_ground.sitl.armbuild import build_elf, qemu_echo_build, qemu_firmware_build
from ada_ground.sitl.qemu import QemuBoard
from tests._arm import require_tools


@pytest.fixture(scope="module")
def echo_elf():
    require_tools("arm-none-eabi-gcc", "qemu-system-arm")
    return build_elf(qemu_echo_build())


def _recv_exactly(sock: socket.socket, n: int, timeout_s: float = 10.0) -> bytes:
    sock.settimeout(timeout_s)
    got = b""
    while len(got) < n:
        chunk = sock.recv(65536)
        if not chunk:
            break
        got += chunk
    return got


def _query(sock: socket.socket) -> dict[str, int]:
    sock.sendall(b"ADA?QRY\n")
    sock.settimeout(5)
    line = b""
    while not line.endswith(b"\n"):
        line += sock.recv(1)
    fields = dict(re.findall(r"(\w+)=(\d+)", line.decode()))
    return {k: int(v) for k, v in fields.items()}


def test_bringup_board_echoes_every_byte_and_keeps_time(echo_elf, tmp_path):
    """Startup code, vector table, interrupt-driven UART and timer on the emulated M4:
    64 kB of random bytes come back bit for bit through the 1-byte UART buffer and the
    512-byte RX ring; the board's clock runs at wall-clock rate; the stack stays painted."""
    with QemuBoard(echo_elf, tmp_path / "console.txt") as board:
        with socket.create_connection(("127.0.0.1", board.port)) as sock:
            first = _query(sock)
            assert first["le"] == 1  # little-endian, unaligned load through memcpy
            data = os.urandom(64 * 1024)
            sender = threading.Thread(target=sock.sendall, args=(data,))
            sender.start()  # both directions at once, as a real link
            assert _recv_exactly(sock, len(data)) == data
            sender.join()
            t0 = time.monotonic()
            a = _query(sock)
            time.sleep(0.5)
            b = _query(sock)
            wall_us = (time.monotonic() - t0) * 1e6
        assert 0.4e6 < b["us"] - a["us"] <= wall_us * 1.05 + 2e4
        assert 0 < b["stack"] < 2048  # a few frames deep; the painted rest was never touched
        assert "echo up" in board.console()
        assert "FAULT" not in board.console()


def test_under_icount_the_board_timer_counts_executed_instructions(echo_elf, tmp_path):
    """The method of the loop-cost figure on ARM: with ``-icount shift=0`` each executed
    instruction is 1 ns of the board's clock, so a loop of exactly 4 000 002 instructions
    takes 100 000 ticks of the 25 MHz timer (40 instructions each), within the two timer
    reads around it. Without icount the same loop takes whatever the host gives it."""
    with QemuBoard(echo_elf, tmp_path / "console.txt", icount=True) as board:
        with socket.create_connection(("127.0.0.1", board.port)) as sock:
            ticks = _query(sock)["loop_ticks"]
    assert 100_000 <= ticks <= 100_002


def _ada_ground(*args: str, timeout_s: float = 120) -> subprocess.CompletedProcess[str]:
    """The real CLI in its own process, as a user runs it."""
    exe = Path(sys.executable).parent / "ada-ground"
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=timeout_s)


@pytest.fixture(scope="module")
def firmware_board(tmp_path_factory):
    require_tools("arm-none-eabi-gcc", "qemu-system-arm")
    elf = build_elf(qemu_firmware_build())
    with QemuBoard(elf, tmp_path_factory.mktemp("qemu") / "console.txt") as board:
        yield board


def test_firmware_on_the_emulated_m4_serves_its_parameters_to_the_cli(firmware_board):
    """``ada-ground params list --port socket://...`` against the ARM build: every row of
    the table, with its default, through the real CLI over the emulated UART."""
    from firmware_protocol.params import PARAMS

    done = _ada_ground("params", "list", "--port", firmware_board.url, "--timeout", "10")
    assert done.returncode == 0, done.stderr + firmware_board.console()
    for p in PARAMS:
        assert p.name in done.stdout
    assert "FAULT" not in firmware_board.console()


def test_firmware_on_the_emulated_m4_dives_and_its_logs_download_bit_exact(firmware_board,
                                                                           tmp_path):
    """A 2 s dive at the stub's fixed pressure, then ``ada-ground download-logs``: the
    EEPROM v2 and RAM images decode with the ground's own readers (CRC-32 by zlib over the
    ARM build's table CRC), and hold what a fixed pressure must give: depth 0 (p0 is the
    pressure at the start) in every record and sample."""
    from ada_ground.logfolder import read_log_folder

    url = firmware_board.url
    done = _ada_ground("params", "set", "DIVE_DURATION", "2", "--port", url)
    assert done.returncode == 0, done.stderr
    done = _ada_ground("dive", "start", "--port", url, "--wait", "30")
    assert done.returncode == 0, done.stderr + firmware_board.console()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        status = _ada_ground("dive", "status", "--port", url)
        if "surfaced" in status.stdout.lower():
            break
        time.sleep(1)
    else:
        pytest.fail(f"no surfacing: {status.stdout} {firmware_board.console()}")
    out = tmp_path / "logs"
    done = _ada_ground("download-logs", url, "--out", str(out))
    assert done.returncode == 0, done.stderr + firmware_board.console()
    folder = read_log_folder(out)
    assert folder.images["eeprom.bin"][:4] == b"ADA2"
    records = folder.frames["records_2hz.parquet"]
    samples = folder.frames["samples_40hz.parquet"]
    assert 3 <= len(records) <= 6  # 2 s at 2 Hz
    assert 70 <= len(samples) <= 90  # 2 s at 40 Hz
    assert float(abs(records["z_m"]).max()) < 1e-3
    assert float(abs(samples["z_m"]).max()) < 1e-3
    console = firmware_board.console()
    assert "FAULT" not in console
    stacks = [int(s) for s in re.findall(r"stack=(\d+)", console)]
    assert stacks and max(stacks) < 8 * 1024  # the Teensy budget's stack reserve


def test_firmware_on_the_emulated_m4_sleeps_between_events_and_keeps_40_hz(firmware_board):
    """Asleep (WFI) between loops, step pulses and bytes, woken by the board's alarm
    timer: the loop count follows the wall clock at 40 Hz (an alarm that never fires
    stalls it), and the time awake is a small part of each period (a board that polls
    is awake all of it)."""
    def loops() -> tuple[int, float]:
        rows = re.findall(r" k=(\d+) state=\d+ max_ticks=\d+ loop_ticks=\d+ sum_ticks=(\d+)",
                          firmware_board.console())
        return int(rows[-1][0]), int(rows[-1][1]) / (40 * 0.025 * 25e6)

    deadline = time.monotonic() + 10
    while "LOOPS" not in firmware_board.console() and time.monotonic() < deadline:
        time.sleep(0.1)
    k0, _ = loops()
    t0 = time.monotonic()
    time.sleep(3.0)
    k1, awake = loops()
    wall_loops = (time.monotonic() - t0) * 40
    assert wall_loops - 80 <= k1 - k0 <= wall_loops + 40  # reports come every 40 loops
    assert awake < 0.2, f"awake {awake:.0%} of the last 40 periods"
