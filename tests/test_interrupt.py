"""Ctrl-C (SIGINT) of a real `ada-ground` process says what was interrupted and what is
left, exit code 130 (issue 14, item 3). Typer turns a KeyboardInterrupt into a silent
exit 130 (typer/core.py ``_main``); commands catch it first (``cli/_errors.on_interrupt``)."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest

from ada_ground.logfolder import read_log_folder
from ada_ground.station import download
from tests._cli import ROOT, one_line, popen
from tests._ground import cli, served_dived_agent

pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope="module")
def paced():
    """A dived agent on 127.0.0.1 paced at 38400 baud: a download lasts about 2 s."""
    with served_dived_agent(seed=21, baud=38400, dive_s=40.0, timeout_s=60.0) as agent:
        yield agent


def _interrupt_when(proc, ready, timeout_s: float = 30.0) -> tuple[int, str]:
    t0 = time.monotonic()
    while not ready() and proc.poll() is None:
        assert time.monotonic() - t0 < timeout_s
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    return proc.returncode, err


def test_ctrl_c_during_a_download_keeps_the_partial_state_and_says_resume(
        paced, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    url, responder = paced
    out = tmp_path / "dive1"
    proc = popen(["download-logs", url, "--out", str(out)], cwd=ROOT)
    code, err = _interrupt_when(proc, lambda: (out / download.PARTIAL).exists())
    line = one_line(err)
    kept = download.partial_bytes(out)
    assert code == 130 and kept is not None and kept > 0, err
    assert line == (f"ada-ground: interrupted: download into {out}: the {kept} bytes received "
                    f"are kept in {out}/{download.PARTIAL}; `ada-ground download-logs {url} "
                    f"--out {out} --resume` continues from them")
    assert not (out / "meta.json").exists()
    code, stdout, err = cli(capsys, "download-logs", url, "--out", str(out), "--resume")
    assert code == 0, err
    logs = responder.agent.logs()
    folder = read_log_folder(out)
    assert folder.images["eeprom.bin"] == logs[1] and folder.images["ram.bin"] == logs[2]
    assert folder.meta["download"]["resumed_bytes"] >= kept - 90 * 2  # probes re-fetched


def test_ctrl_c_before_anything_arrived_says_so(tmp_path: Path) -> None:
    """Interrupted while it waits for a heartbeat that never comes (a silent TCP peer)."""
    import socket

    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(1)
        host, port = silent.getsockname()
        out = tmp_path / "dive2"
        proc = popen(["download-logs", f"tcp:{host}:{port}", "--out", str(out),
                      "--timeout", "30"], cwd=ROOT)
        silent.settimeout(30)
        conn, _ = silent.accept()  # connected: now it waits for a heartbeat
        code, err = _interrupt_when(proc, lambda: True)
        conn.close()
    assert code == 130
    assert one_line(err) == (f"ada-ground: interrupted: download into {out}: nothing was "
                             "received yet; run the command again")
    assert not out.exists()


def test_ctrl_c_of_a_command_without_its_own_note_is_still_one_line(tmp_path: Path) -> None:
    import socket

    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(1)
        host, port = silent.getsockname()
        proc = popen(["params", "list", "--port", f"tcp:{host}:{port}", "--timeout", "30"],
                     cwd=ROOT)
        silent.settimeout(30)
        conn, _ = silent.accept()
        code, err = _interrupt_when(proc, lambda: True)
        conn.close()
    assert code == 130 and one_line(err) == "ada-ground: interrupted (Ctrl-C)"


@pytest.mark.slow
def test_ctrl_c_of_sim_run_counts_the_complete_folders(tmp_path: Path) -> None:
    out = tmp_path / "o"
    proc = popen(["sim", "run", "--plan", "hold", "--trials", "30", "--out", str(out)],
                 cwd=ROOT)
    code, err = _interrupt_when(proc, lambda: (out / "trial-001" / "meta.json").exists(), 60)
    done = sorted(p.parent.name for p in out.glob("trial-*/meta.json"))
    assert code == 130 and 2 <= len(done) < 30
    assert one_line(err) == (f"ada-ground: interrupted: sim run: {len(done)} complete log "
                             f"folders in {out} (trial-000 .. {done[-1]}), the rest not written;"
                             " run again with --overwrite for all of them")
    for d in done:
        read_log_folder(out / d)  # whole, every sha256 checked
