"""`sim serve` says where its flash is and what it restored; two servers never share one
flash file unless both are given it (issue 14, item 7). Real processes, real files."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

from tests._cli import ROOT, popen
from tests._ground import cli

pytestmark = pytest.mark.timeout(120)


class Served:
    """A running `ada-ground sim serve ...`; its banner lines once it listens."""

    def __init__(self, *args: str) -> None:
        self.proc = popen(["sim", "serve", "--baud", "0", "--speed", "20", "--duration", "60",
                           *args], cwd=ROOT)
        self.out: list[str] = []
        self.err: list[str] = []
        assert self.proc.stderr is not None and self.proc.stdout is not None
        for line in self.proc.stderr:  # flash line, then "simulated ADA ...; Ctrl-C stops it"
            self.err.append(line.rstrip())
            if "Ctrl-C stops it" in line:
                break
        else:
            raise AssertionError("\n".join(self.err))
        if "--tcp" in args:
            self.out.append(self.proc.stdout.readline().rstrip())
        if "--pty" in args:
            self.out.append(self.proc.stdout.readline().rstrip())

    @property
    def flash_line(self) -> str:
        return next(ln for ln in self.err if ln.startswith("flash: "))

    def url(self) -> str:
        m = re.search(r"tcp: ([\d.]+):(\d+)", "\n".join(self.out))
        assert m, self.out
        return f"tcp:{m[1]}:{m[2]}"

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.communicate()


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_server_says_what_it_restored_and_only_its_own_address_restores_it(
        capsys: pytest.CaptureFixture[str]) -> None:
    state = Path(os.environ["XDG_STATE_HOME"]) / "ada-ground" / "sim-flash"
    port = _free_port()
    first = Served("--tcp", f"127.0.0.1:{port}")
    try:
        mine = state / f"tcp-127.0.0.1-{port}.json"
        assert first.flash_line == f"flash: {mine}: factory parameters"
        code, _, err = cli(capsys, "params", "set", "CTRL_LAMBDA", "0.9", "--port", first.url())
        assert code == 0, err
    finally:
        first.stop()
    again = Served("--tcp", f"127.0.0.1:{port}")
    other_port = _free_port()
    other = Served("--tcp", f"127.0.0.1:{other_port}")
    try:
        assert again.flash_line == (f"flash: {mine}: restored 1 parameter changed from the "
                                    "factory values: CTRL_LAMBDA 0.9")
        code, out, err = cli(capsys, "params", "get", "CTRL_LAMBDA", "--port", again.url())
        assert out.strip() == "CTRL_LAMBDA 0.9", err
        assert other.flash_line == (f"flash: {state / f'tcp-127.0.0.1-{other_port}.json'}: "
                                    "factory parameters")
        code, out, _ = cli(capsys, "params", "get", "CTRL_LAMBDA", "--port", other.url())
        assert out.strip() == "CTRL_LAMBDA 0.8"
    finally:
        again.stop()
        other.stop()


def test_two_pty_servers_get_two_files_unless_both_are_given_one(tmp_path: Path) -> None:
    state = Path(os.environ["XDG_STATE_HOME"]) / "ada-ground" / "sim-flash"
    a, b = Served("--pty"), Served("--pty")
    try:
        assert a.flash_line == f"flash: {state / 'pty.json'}: factory parameters"
        assert b.flash_line == (f"flash: {state / 'pty-2.json'} (pty.json is in use by "
                                "another sim serve): factory parameters")
    finally:
        a.stop()
        b.stop()
    shared = tmp_path / "shared.json"
    a = Served("--pty", "--flash", str(shared))
    b = Served("--pty", "--flash", str(shared))
    memory = Served("--pty", "--flash", "")
    try:
        assert a.flash_line == f"flash: {shared}: factory parameters"
        assert b.flash_line == (f"flash: {shared} (shared with another sim serve, pid "
                                f"{a.proc.pid}, as --flash asked): factory parameters")
        assert memory.flash_line == ("flash: memory only (nothing is kept after the server "
                                     "stops): factory parameters")
    finally:
        for s in (a, b, memory):
            s.stop()
