"""A second demo just works and the Makefile's targets say and do what they should
(issue 14, items 5 and 6). The demo is the real one, made small (1 trial, speed 64)."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from tests._cli import ROOT, one_line, popen, run_cli

SMALL = ["--trials", "1", "--speed", "64"]


def _leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if ".partial-" in p.name or ".old-" in p.name)


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_demo_twice_replaces_the_first_only_once_the_second_is_complete(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "demo-out"
    code, stdout, err = run_cli(["demo", "--out", str(out), *SMALL], capsys, monkeypatch)
    assert code == 0, err
    # the closing line is a command to copy: whole on one line (not wrapped at 80 columns
    # as rich does off a tty), naming this environment's viewer and the recording
    last = stdout.strip().splitlines()[-1]
    viewer, rrd = last.split(" or run: ")[1].split(" ")
    assert (Path.cwd() / viewer).is_file()  # an absolute path stays one
    assert Path(rrd) == out / "report" / "report.rrd" and Path(rrd).is_file()
    metrics = out / "report" / "metrics.json"
    first = metrics.stat()
    sources = [t["source"] for t in json.loads(metrics.read_text())["trials"]]
    assert sources[0] == "dive-python" and all(not s.startswith("/") for s in sources)

    code, _, err = run_cli(["demo", "--out", str(out), *SMALL], capsys, monkeypatch)
    assert code == 2 and one_line(err) == (
        f"ada-ground: {out}: already holds a demo; --overwrite replaces it (the new one is "
        "built beside it and swapped in when complete)")

    proc = popen(["demo", "--out", str(out), "--overwrite", *SMALL], cwd=tmp_path)
    t0 = time.monotonic()
    while not any((p / "dive-python").exists() for p in tmp_path.glob("demo-out.partial-*")):
        assert proc.poll() is None and time.monotonic() - t0 < 60
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert one_line(err) == (f"ada-ground: interrupted: demo: {out}: the previous demo is "
                             "untouched (the unfinished one is removed)")
    same = metrics.stat()
    assert (same.st_ino, same.st_mtime_ns) == (first.st_ino, first.st_mtime_ns)
    assert _leftovers(tmp_path) == []

    code, _, err = run_cli(["demo", "--out", str(out), "--overwrite", *SMALL], capsys,
                           monkeypatch)
    assert code == 0, err
    assert metrics.stat().st_ino != first.st_ino and _leftovers(tmp_path) == []
    assert (out / "dive-python" / "meta.json").is_file()
    assert (out / "legacy" / "ADA_EEPROM.bin").stat().st_size == 2048


def test_demo_leaves_a_folder_of_other_files_alone(tmp_path, capsys, monkeypatch):
    mine = tmp_path / "notes"
    mine.mkdir()
    (mine / "thesis.tex").write_text("x")
    code, _, err = run_cli(["demo", "--out", str(mine), "--overwrite"], capsys, monkeypatch)
    assert code == 2 and one_line(err) == (f"ada-ground: {mine}: holds files that are not a "
                                           "demo; choose another --out")
    assert (mine / "thesis.tex").read_text() == "x"


@pytest.mark.skipif(shutil.which("make") is None, reason="make not installed")
def test_makefile_targets() -> None:
    def dry(target: str) -> str:
        return subprocess.run(["make", "-n", "-C", str(ROOT), target], capture_output=True,
                              text=True, check=True).stdout

    assert "ada-ground demo --out demo-out --overwrite" in dry("demo")
    clean = dry("clean")
    assert "demo-out" in clean and ".venv" not in clean
    assert "rm -rf .venv" in dry("clean-venv")
    assert "rm -rf .venv" in dry("distclean") and "demo-out" in dry("distclean")
    stamp = subprocess.run(["make", "-n", "-B", "-C", str(ROOT), ".venv/.installed-stamp"],
                           capture_output=True, text=True, check=True).stdout.splitlines()
    said = [i for i, ln in enumerate(stamp) if ln.startswith("echo \"make: [")]
    venv = next(i for i, ln in enumerate(stamp) if " -m venv " in ln)
    pip = next(i for i, ln in enumerate(stamp) if "pip install --quiet -e" in ln)
    assert len(said) == 3 and said[0] < venv < said[1] < said[2] < pip
