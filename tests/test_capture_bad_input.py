"""docs/reliability.md's bad-input rows for the published firmware's path: a port that says
nothing, one that sends other text, a dump cut mid-block at the timeout, binary garbage.

Each runs the real CLI in this process on a real pseudo-terminal and checks the one line
a user sees, exit code 2, and that ``--out`` was not created.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from firmware_protocol import textdump
from tests._ground import cli, pty_sending
from tests.test_published_sim import dived

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")

GPS = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n"
GARBAGE = np.random.default_rng(7).integers(0, 256, 3000, dtype=np.uint8).tobytes()


def _cut_dump() -> bytes:
    block = dived()[1].sketch.block
    cut = block.index(b"\n", len(block) // 2) + 1  # a line end in the middle
    return textdump.UP_LINE.encode() * 3 + block + block[:cut]


def _two_disagreeing() -> bytes:
    block = dived()[1].sketch.block
    at = block.index(b".", block.index(b"\n") + 1) + 3  # third decimal of line 2
    other = block[:at] + (b"7" if block[at:at + 1] != b"7" else b"8") + block[at + 1:]
    return textdump.UP_LINE.encode() * 3 + block + other


# (what the port sends, repeat it, extra options, the line's expected text); the dumps sent
# once get 4 s, time enough to arrive whole on a loaded machine
CASES = [
    (b"", False, [], "agent not answering: nothing arrived within 2 s (an ADA running the "
     "published firmware is silent until its dive: `download-logs --published` waits for its "
     "dump)"),
    (b"", False, ["--published"], "capture stopped at --timeout 2 s: nothing arrived (an ADA "
     "running the published firmware prints nothing until its dive starts); nothing written"),
    (GPS, True, [], "bytes of text arrived ('$GPGGA,123519,4807.038,N,01131.000,E,1,0...'), "
     "neither MAVLink nor the published firmware's dump (wrong baud rate, or not an ADA?)"),
    (GPS, True, ["--published"], "bytes of text ('$GPGGA,123519,4807.038,N,01131.000,E,1,0'), "
     "none of it the published firmware's dump; nothing written"),
    (_cut_dump, False, ["--timeout", "4"], "capture stopped at --timeout 4 s: lines "
     "1282-2560 of 2560 have fewer than 2 copies (1 block end arrived); nothing written"),
    (_two_disagreeing, False, ["--timeout", "4"], "capture stopped at --timeout 4 s: its "
     "blocks disagree on line 2 of 2560 and no further copy decided them; nothing written"),
    (GARBAGE, True, [], "bytes arrived but no MAVLink HEARTBEAT (wrong baud rate, or not an "
     "ADA?)"),
    (GARBAGE, True, ["--published"], "bytes, not text: not the published firmware's dump "
     "(wrong baud rate, or another device?); nothing written"),
]


@pytest.mark.parametrize(("sends", "repeat", "extra", "expected"), CASES)
def test_bad_port_is_one_line_exit_2_nothing_written(sends, repeat, extra, expected, capsys,
                                                     tmp_path) -> None:
    data = sends() if callable(sends) else sends
    out = tmp_path / "out"
    with pty_sending(data, repeat=repeat, after_open=True) as (path, _):
        code, _, err = cli(capsys, "download-logs", path, "--out", str(out), "--timeout", "2",
                           *extra)  # a second --timeout wins
    lines = [ln for ln in err.splitlines() if ln.startswith("ada-ground: ")]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith(f"ada-ground: {path}: "), err
    assert expected in lines[0]
    assert not out.exists()
