"""Run the real ``ada-ground`` as a user does: in-process (its error guard and all) or as
a process, returning the exit code and what it printed."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ADA = Path(sys.executable).with_name("ada-ground")
ROOT = Path(__file__).resolve().parents[1]


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str],
            monkeypatch: pytest.MonkeyPatch) -> tuple[int, str, str]:
    """``ada-ground ARGV`` in this process: (exit code, stdout, stderr)."""
    from ada_ground.cli.main import main

    monkeypatch.setattr(sys, "argv", ["ada-ground", *argv])
    code = 0
    try:
        main()
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> str:
    """The single ``ada-ground: ...`` line of ``err`` (AssertionError otherwise)."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("ada-ground: "), err
    assert "Traceback" not in err
    return lines[0]


def env(**extra: str) -> dict[str, str]:
    """The environment of a user's shell, without an activated venv."""
    e = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    e.update(extra)
    return e


def popen(argv: list[str], cwd: Path, **kw: object) -> subprocess.Popen[str]:
    """``ada-ground ARGV`` as its own process, text pipes."""
    return subprocess.Popen([str(ADA), *argv], cwd=cwd, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env(PYTHONUNBUFFERED="1"), **kw)
