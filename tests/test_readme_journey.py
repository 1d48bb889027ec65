"""The README's "journey by hand", typed line by line into an interactive bash on a
pseudo-terminal, as a user does it: a folder with the repository's plans and its venv
(not activated), the README's code block parsed, the pty path the server prints put in
for the example one. Every command must succeed; the live view gets Ctrl-C once it shows
the agent surfaced; `kill %1` must stop the server (issue 14, "Done when")."""

from __future__ import annotations

import os
import pty
import re
import select
import shutil
import signal
import sys
import time
from pathlib import Path

import pytest

from tests._cli import ROOT

PROMPT = "README-JOURNEY$ "
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b[()][A-Z0-9]|\r")


def journey_lines(readme: str) -> list[str]:
    """The commands of the code block under '## The journey by hand'."""
    section = readme.split("## The journey by hand", 1)[1]
    block = re.search(r"```sh\n(.*?)```", section, re.S)
    assert block is not None
    return [ln for ln in block.group(1).splitlines() if ln.strip()]


class Shell:
    """An interactive bash on a pty (job control on, as in a terminal)."""

    def __init__(self, cwd: Path) -> None:
        self.pid, self.fd = pty.fork()
        if self.pid == 0:  # the child: a user's shell, venv not activated
            os.chdir(cwd)
            env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV",)}
            env.update(PS1=PROMPT, TERM="xterm-256color", COLUMNS="120", LINES="40")
            os.execvpe("bash", ["bash", "--norc", "--noprofile", "-i"], env)
        self.text = ""
        self.expect(re.escape(PROMPT), 20)

    def read(self, timeout_s: float) -> None:
        r, _, _ = select.select([self.fd], [], [], timeout_s)
        if r:
            try:
                self.text += ANSI.sub("", os.read(self.fd, 65536).decode("utf-8", "replace"))
            except OSError:
                pass

    def expect(self, pattern: str, timeout_s: float, since: int = 0) -> re.Match[str]:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            m = re.compile(pattern).search(self.text, since)
            if m:
                return m
            self.read(0.1)
        raise AssertionError(f"no {pattern!r} within {timeout_s} s; the terminal shows:\n"
                             + self.text[-4000:])

    def type(self, line: str) -> int:
        start = len(self.text)
        os.write(self.fd, line.encode() + b"\r")
        return start

    def run(self, line: str, timeout_s: float) -> str:
        """Type ``line``, wait for the prompt, check the exit status; what it printed."""
        start = self.type(line)
        self.expect(re.escape(PROMPT), timeout_s, start + len(line))
        out = self.text[start:]
        probe = 'echo "exit=$?"'
        check = self.type(probe)
        code = self.expect(r"exit=(\d+)", 10, check + len(probe))
        self.expect(re.escape(PROMPT), 10, code.end())
        assert code.group(1) == "0", f"{line!r} failed:\n{out}"
        return out

    def close(self) -> None:
        try:
            os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)
        except (ProcessLookupError, ChildProcessError):
            pass
        os.close(self.fd)


@pytest.mark.slow
@pytest.mark.timeout(240)
@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_the_readme_journey_works_typed_as_written(tmp_path: Path) -> None:
    venv = Path(sys.executable).parent.parent  # the venv this test runs in
    lines = journey_lines((ROOT / "README.md").read_text())
    assert "sim serve --pty" in lines[0] and "&" in lines[0]
    work = tmp_path / "clone"
    work.mkdir()
    shutil.copytree(ROOT / "plans", work / "plans")
    (work / ".venv").symlink_to(venv)
    sh = Shell(work)
    served = False
    try:
        start = sh.type(lines[0]) + len(lines[0])  # after the echo of the typed line
        server_pid = int(sh.expect(r"\[1\] (\d+)", 20, start).group(1))
        path = sh.expect(r"pty: (/dev/\S+)", 60, start).group(1)
        sh.expect(r"Ctrl-C stops it", 30, start)
        served = True
        for line in lines[1:]:
            if line.startswith("P="):
                line = re.sub(r"^P=\S+", f"P={path}", line)
            if " connect " in line:  # the live view, until the agent has surfaced
                begin = sh.type(line)
                sh.expect(r"dive state\s+(diving|surfacing)", 60, begin)
                sh.expect(r"dive state\s+surfaced", 90, begin)
                os.write(sh.fd, b"\x03")
                sh.expect(re.escape(PROMPT), 20, begin + len(line))
                continue
            if line.startswith("kill %1"):
                sh.run(line, 20)
                served = not _gone(server_pid, 10.0)
                continue
            out = sh.run(line, 120)
            if "params list" in line:
                assert "CTRL_LAMBDA" in out
            if "download-logs" in line:
                assert re.search(r"dive1: 2 logs, \d+ bytes", out), out
        assert (work / "dive1" / "meta.json").is_file()
        assert (work / "report1" / "report.html").is_file()
        assert "Running" not in sh.run("jobs", 10)
        assert served is False, "kill %1 did not stop the server"
    finally:
        sh.close()
        if served:
            os.kill(server_pid, signal.SIGKILL)


def _gone(pid: int, timeout_s: float) -> bool:
    """True once process ``pid`` has ended (bash reaps its job)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False
