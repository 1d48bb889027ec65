"""Run an ARM build of ADA's firmware on QEMU's emulated Cortex-M4 board (mps2-an386).

The board's UART0 is a TCP server on 127.0.0.1 (``socket://127.0.0.1:PORT`` for any
ground-station command); UART1, the debug console, goes to a text file. With
``icount=True`` QEMU advances its clock by exactly 1 ns per executed instruction
(``-icount shift=0``), so the board's 25 MHz timer counts instructions in steps of 40.
"""

from __future__ import annotations

import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

from ada_ground.sitl.armbuild import FirmwareBuildError, require_tool

QEMU = "qemu-system-arm"
QEMU_APT_PACKAGES = ("qemu-system-arm",)
MACHINE = "mps2-an386"
#: Instructions per tick of the board's 25 MHz timer under ``-icount shift=0`` (1 ns each).
INSNS_PER_TICK_ICOUNT = 40


class QemuError(FirmwareBuildError):
    """The emulator did not start or the program on it stopped."""


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class QemuBoard:
    """One running emulated board; use as a context manager (the process is ended on exit)."""

    elf: Path
    console_path: Path
    icount: bool = False
    port: int = field(default_factory=free_tcp_port)
    proc: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        return f"socket://127.0.0.1:{self.port}"

    def command(self) -> list[str]:
        cmd = [
            require_tool(QEMU, QEMU_APT_PACKAGES), "-M", MACHINE, "-nographic",
            "-monitor", "none", "-kernel", str(self.elf),
            "-serial", f"tcp:127.0.0.1:{self.port},server=on,wait=off,nodelay=on",
            "-serial", f"file:{self.console_path}",
        ]
        if self.icount:
            cmd += ["-icount", "shift=0,align=off,sleep=on"]
        return cmd

    def start(self, timeout_s: float = 10.0) -> QemuBoard:
        self.console_path.write_text("")
        self.proc = subprocess.Popen(self.command(), stdin=subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                out = self.proc.stdout.read().decode(errors="replace") if self.proc.stdout else ""
                raise QemuError(f"{QEMU} exited with {self.proc.returncode}: {out.strip()}")
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=0.2).close()
                return self
            except OSError:
                time.sleep(0.05)
        self.stop()
        raise QemuError(f"{QEMU}: UART0 did not listen on port {self.port} in {timeout_s} s")

    def console(self) -> str:
        """What the board printed on its debug console so far."""
        return self.console_path.read_text(errors="replace")

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def __enter__(self) -> QemuBoard:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
