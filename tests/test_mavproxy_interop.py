"""MAVProxy (a real, independent MAVLink peer) against `ada-ground sim serve --tcp`.

MAVProxy lists and sets parameters, starts a dive with COMMAND_LONGs and downloads both
logs with its own LOG_REQUEST_DATA logic; `ada-ground download-logs` on the same server
must get the same bytes. MAVProxy is driven through its stdin, one command at a time,
waiting for its own output lines.
"""

from __future__ import annotations

import os
import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from firmware_protocol.params import PARAMS

BIN = Path(sys.executable).parent
MAVPROXY = BIN / "mavproxy.py"
ADA = BIN / "ada-ground"

pytestmark = [pytest.mark.slow, pytest.mark.timeout(150),
              pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy not installed")]


class Proc:
    """A subprocess whose output lines can be waited for."""

    def __init__(self, args: list[str], cwd: Path, stdin: bool = False,
                 env: dict[str, str] | None = None) -> None:
        self.p = subprocess.Popen(args, cwd=cwd, text=True, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT,
                                  stdin=subprocess.PIPE if stdin else subprocess.DEVNULL,
                                  env={**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})})
        self.lines: queue.Queue[str] = queue.Queue()
        self.log: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.p.stdout is not None
        for line in self.p.stdout:
            self.lines.put(line)

    def expect(self, pattern: str, timeout_s: float) -> re.Match[str]:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            try:
                line = self.lines.get(timeout=0.1)
            except queue.Empty:
                continue
            self.log.append(line)
            m = re.search(pattern, line)
            if m:
                return m
        raise AssertionError(f"no {pattern!r} within {timeout_s} s; output:\n"
                             + "".join(self.log[-40:]))

    def send(self, line: str) -> None:
        assert self.p.stdin is not None
        self.p.stdin.write(line + "\n")
        self.p.stdin.flush()

    def stop(self) -> None:
        if self.p.stdin is not None:
            try:
                self.p.stdin.close()
            except OSError:
                pass
        try:
            self.p.wait(5)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait(5)


def test_mavproxy_lists_sets_and_downloads_the_same_bytes(tmp_path, firmware):
    serve = Proc([str(ADA), "sim", "serve", "--tcp", "127.0.0.1:0", "--speed", "20",
                  "--baud", "0", "--flash", str(tmp_path / "flash.json"),
                  "--duration", "120", "--firmware", firmware], tmp_path)
    mav = None
    try:
        host, port = serve.expect(r"tcp: ([\d.]+):(\d+)", 60).groups()
        mav = Proc([str(MAVPROXY), "--master", f"tcp:{host}:{port}", "--no-state",
                    "--default-modules", "log,param,cmdlong"], tmp_path, stdin=True)
        mav.expect(r"Detected vehicle 1:1", 30)
        mav.send("param fetch")
        mav.expect(r"Received 28 parameters", 20)
        mav.send("param set CTRL_LAMBDA 1.5")
        mav.send("param set DIVE_DURATION 5")
        time.sleep(1.5)
        mav.send("param show CTRL_LAMBDA")
        mav.expect(r"CTRL_LAMBDA\s+1\.5", 10)
        mav.send("long COMPONENT_ARM_DISARM 1")
        mav.expect(r"COMPONENT_ARM_DISARM: ACCEPTED", 10)
        mav.send("long MISSION_START")
        mav.expect(r"MISSION_START: ACCEPTED", 10)
        time.sleep(2.0)  # ~5 s homing + 5 s dive at speed 20, plus surfacing
        for _ in range(20):
            mav.send("log list")
            m = mav.expect(r"(No logs|Log 2\s+numLogs 2)", 10)
            if m.group(1) != "No logs":
                break
            time.sleep(0.5)
        mav.send("log download 1 log1.bin")
        mav.expect(r"Finished downloading log1.bin", 30)
        mav.send("log download 2 log2.bin")
        mav.expect(r"Finished downloading log2.bin", 30)
        mav.stop()
        mav = None

        out = tmp_path / "ours"
        ours = subprocess.run([str(ADA), "download-logs", f"socket://{host}:{port}",
                               "--out", str(out)], capture_output=True, text=True, timeout=60)
        assert ours.returncode == 0, ours.stderr
        assert (out / "eeprom.bin").read_bytes() == (tmp_path / "log1.bin").read_bytes()
        assert (out / "ram.bin").read_bytes() == (tmp_path / "log2.bin").read_bytes()
        got = subprocess.run([str(ADA), "params", "get", "CTRL_LAMBDA", "--port",
                              f"socket://{host}:{port}"], capture_output=True, text=True,
                             timeout=60)
        assert got.stdout.strip() == "CTRL_LAMBDA 1.5", got.stderr
    finally:
        if mav is not None:
            mav.stop()
        serve.p.terminate()
        serve.stop()


def test_mavproxy_with_its_default_modules_gets_the_list_at_once_and_the_range(tmp_path):
    """MAVProxy's default modules try FTP for the parameter list first; the agent's NAK
    makes it fall back at once (before: its request timed out after ~11 s). A refused value's
    STATUSTEXT keeps its range. With pymavlink's custom mode map MAVProxy names our states."""
    serve = Proc([str(ADA), "sim", "serve", "--tcp", "127.0.0.1:0", "--speed", "20",
                  "--baud", "0", "--flash", "", "--duration", "60"], tmp_path)
    home = tmp_path / "home"
    (home / ".pymavlink").mkdir(parents=True)
    (home / ".pymavlink" / "custom_mode_map.json").write_text(
        '{"12": {"0": "IDLE", "1": "ARMED", "2": "DIVING", "3": "SURFACING", "4": "SURFACED"}}')
    mav = None
    try:
        host, port = serve.expect(r"tcp: ([\d.]+):(\d+)", 60).groups()
        mav = Proc([str(MAVPROXY), "--master", f"tcp:{host}:{port}", "--no-state"], tmp_path,
                   stdin=True, env={"HOME": str(home)})
        mav.expect(r"Detected vehicle 1:1", 30)
        seen = time.monotonic()
        mav.expect(r"Mode IDLE", 10)
        mav.expect(rf"Received {len(PARAMS)} parameters", 15)
        list_s = time.monotonic() - seen
        print(f"FIGURE MAVProxy (default modules): full parameter list {list_s:.2f} s after it "
              "saw the agent (no FTP NAK: ~11.8 s)")
        assert list_s < 5.0
        mav.send("param set CTRL_LAMBDA 99")
        mav.expect(r"CTRL_LAMBDA must be 0\.05\.\.5 1/s, not 99", 10)
    finally:
        if mav is not None:
            mav.stop()
        serve.p.terminate()
        serve.stop()
