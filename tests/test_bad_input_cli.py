"""The bad-input table of docs/reliability.md, offline rows: one line, exit 2, nothing written.

Runs the real CLI in-process (``ada_ground.cli.main.main`` with its error guard), so
the line checked is the one a user sees on stderr.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from firmware_protocol import eeprom_v2, ramlog
from firmware_protocol.params import PARAMS

PLANS = Path(__file__).resolve().parents[1] / "plans"


@pytest.fixture(scope="module")
def bad(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder of broken inputs, one per row."""
    d = tmp_path_factory.mktemp("bad")
    (d / "notutf8.toml").write_bytes(b"\x9e\x00")
    (d / "unknown.toml").write_text('name = "hold"\nbogus = 1\n')
    (d / "range.toml").write_text('name = "hold"\n[gains]\nCTRL_LAMBDA = 99\n')
    (d / "syntax.toml").write_text('name = "hold\n')
    (d / "p_range.json").write_text('{"CTRL_LAMBDA": 99}')
    (d / "p_syntax.json").write_text('{"CTRL_LAMBDA": ')
    (d / "v1short.bin").write_bytes(bytes(2047))
    v2 = bytearray(eeprom_v2.encode(eeprom_v2.from_values([0.1] * 20, [0] * 20, [0] * 20,
                                                          [0] * 20)))
    v2[100] ^= 1
    (d / "v2crc.bin").write_bytes(bytes(v2))
    (d / "ramtrunc.bin").write_bytes(ramlog.encode(ramlog.from_values([0.1] * 100,
                                                                      [0] * 100))[:-5])
    (d / "dump.txt").write_text("garbage\n" * 20)
    (d / "short.key").write_bytes(bytes(10))
    (d / "short.key").chmod(0o600)
    (d / "random2048.bin").write_bytes(np.random.default_rng(2048).bytes(2048))
    (d / "zeros2048.bin").write_bytes(bytes(2048))
    (d / "type.toml").write_text('name = "t"\n[profile]\nkind = "sine"\nperiod_s = true\n')
    (d / "text.toml").write_text('name = "t"\n[profile]\nkind = "sine"\nperiod_s = "30"\n')
    (d / "typo.toml").write_text('[gains]\nCTRL_LAMDA = 0.9\n')
    (d / "notes.txt").write_text("mine\n")
    (d / "badfolder").mkdir()
    (d / "badfolder" / "meta.json").write_text('{"source": "sim"}')
    return d


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str],
            monkeypatch: pytest.MonkeyPatch) -> tuple[int, str]:
    from ada_ground.cli.main import main

    monkeypatch.setattr(sys, "argv", ["ada-ground", *argv])
    with pytest.raises(SystemExit) as info:
        main()
    code = info.value.code if isinstance(info.value.code, int) else 1
    return code, capsys.readouterr().err


CASES = [
    (["analyse", "report", "{d}/v1short.bin"], "v1short.bin: sniff: byte 0: 2047 bytes"),
    (["analyse", "report", "{d}/v2crc.bin"], "eeprom-v2: byte 60: CRC-32 mismatch"),
    (["analyse", "report", "{d}/ramtrunc.bin"], "ram-log: byte 827: image is 827 bytes"),
    (["analyse", "report", "{d}/dump.txt"], "textdump: byte 160: no '----------' separator"),
    (["analyse", "report", "{d}/badfolder"], "meta.json: key 'personality': missing"),
    (["analyse", "report", "{d}/nosuch.bin"], "nosuch.bin: no such file or directory"),
    (["analyse", "report", "{d}/v1short.bin", "--params", "{d}/p_range.json"],
     "p_range.json: parameter CTRL_LAMBDA: 99 is out of range"),
    (["analyse", "report", "{d}/v1short.bin", "--params", "{d}/p_syntax.json"],
     "p_syntax.json: not a JSON/TOML parameter file"),
    (["sim", "run", "--plan", "{d}/missing.toml"], "missing.toml: cannot read"),
    (["sim", "run", "--plan", "{d}/unknown.toml"], "bogus: unknown key"),
    (["sim", "run", "--plan", "{d}/range.toml"], "gains.CTRL_LAMBDA: 99 is out of range"),
    (["sim", "run", "--plan", "{d}/syntax.toml"], "syntax.toml: syntax: Illegal character"),
    (["sim", "run", "--plan", f"{PLANS}/hold.toml", "--controller", "xx"],
     "--controller: 'xx' is not allowed"),
    (["connect", "nosuch://x"], "protocol 'nosuch' not known"),
    (["connect", "sim://?speed=20&faults=corrupt=2"],
     "fault spec: corrupt: '2' is not a number in [0, 1]"),
    (["sim", "run", "--plan", f"{PLANS}/hold.toml", "--trials", "1", "--out", "/dev/null/x"],
     "/dev/null/x/trial-000: cannot prepare folder: Not a directory"),
    (["key", "install", "--key", "{d}/short.key", "--port", "sim://?speed=20"],
     "holds 10 bytes, not a 32-byte key"),
    (["demo", "--out", "/dev/null/x"],  # F4, fixed
     "/dev/null/x: cannot create the output folder: Not a directory"),
    (["sim", "run", "--plan", "{d}/notutf8.toml"],  # F2, fixed
     "notutf8.toml: encoding: byte 0 is not UTF-8"),
    # issue 14
    (["analyse", "report", "{d}/random2048.bin"], "random2048.bin: eeprom-v1: byte 0: record "
     "0: z = 118339.0698 m is beyond the MS5803-01BA's 1300 mbar (|z| <= 13 m): not a log of "
     "the published firmware (--force analyses it anyway)"),
    (["analyse", "report", "{d}/zeros2048.bin"], "zeros2048.bin: eeprom-v1: byte 12: record 0: "
     "gamma = 0.0000 deg is no step of the gear"),
    (["sim", "run", "--plan", "{d}/type.toml"],
     "type.toml: profile.period_s: true is not a number (allowed 1 .. 3600 s)"),
    (["sim", "run", "--plan", "{d}/text.toml"], "text.toml: profile.period_s: '30' is text, "
     "not a number (allowed 1 .. 3600 s; write it without quotes)"),
    (["sim", "run", "--plan", "{d}/typo.toml"], "typo.toml: gains.CTRL_LAMDA: unknown "
     "parameter; did you mean CTRL_LAMBDA? (`ada-ground params list` shows all "
     f"{len(PARAMS)})"),
    (["params", "set", "CTRL_LAMDA", "1", "--port", "sim://?speed=20"],
     "parameter CTRL_LAMDA: unknown parameter; did you mean CTRL_LAMBDA?"),
    (["connect", "udp:127.0.0.1:14550"], "udp:127.0.0.1:14550: UDP links and listening TCP "
     "ports are not something ada-ground opens"),
    (["connect", "tcp:localhost:abc"], "tcp:localhost:abc: expected tcp:HOST:PORT with a port "
     "number, e.g. tcp:127.0.0.1:5760"),
    (["sim", "serve", "--tcp", "localhost:abc"],
     "--tcp: 'abc' is not a port number (HOST:PORT or PORT, e.g. 127.0.0.1:5760)"),
    (["params", "list", "--port", "sim://?speed=20", "--timeout", "0"],
     "--timeout: must be more than 0 s, not 0"),
    (["download-logs", "/dev/ttyACM9", "--out", "{d}/notes.txt"],
     "notes.txt: is a file, not a folder: --out names the log folder to create"),
]


@pytest.mark.parametrize(("argv", "expected"), CASES)
def test_bad_input_is_one_line_exit_2_nothing_written(
    argv: list[str], expected: str, bad: Path, tmp_path: Path,
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    out = tmp_path / "out"
    argv = [a.format(d=bad) for a in argv]
    if argv[0] in ("analyse", "sim") and argv[1] in ("report", "run") and "--out" not in argv:
        argv += ["--out", str(out)]
    code, err = run_cli(argv, capsys, monkeypatch)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("ada-ground: "), err
    assert expected in lines[0]
    assert not out.exists()
