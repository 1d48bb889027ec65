"""Record the published firmware's dump from a port until its blocks agree; keep it as a log folder.

The published sketch prints its 40 Hz RAM log forever, block after block (SPEC.md
"Serial text dump"). A :class:`Capture` (bytes in, no I/O) votes as the bytes arrive
(``textdump.DumpVoter``) and is *done* once every one of the 2560 samples has at least
``blocks`` copies (default 2) and the copies decide it: all agree, or a majority (a
third copy where two disagree). :func:`record` reads a port until then, ``timeout_s``
or Ctrl-C; :func:`write_folder` writes the log folder (SPEC.md "Log folder",
``source = "published"``). What was voted is kept only if complete: every sample
decided by at least two copies (or ``blocks`` = 1 copy where the user asked for one);
otherwise :class:`CaptureError` names the lines that are missing or disagree, and
nothing is written.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import serial

from ada_ground.logfolder import write_log_folder
from ada_ground.station.errors import CaptureError, LinkError
from ada_ground.station.published import SketchMonitor, SketchView
from firmware_protocol import logfolder as lf
from firmware_protocol import ramlog, textdump
from firmware_protocol._layout import param_hash
from firmware_protocol.builds import PUBLISHED_BUILD, PUBLISHED_PERSONALITY
from firmware_protocol.errors import DecodeError
from firmware_protocol.params import complete, controller_of

REVOTE_LINES = 512  # lines between two votes (and at every separator)
MAX_BLOCKS = 100  # the most copies one may ask for
GIVE_UP_AFTER = 22  # blocks beyond those asked for after which a vote that never agrees stops
MAX_BYTES = 16 << 20  # ... or bytes (300 blocks): a port pouring out something else
SNIFF_BYTES = 64 << 10  # what a refusal looks at to say what the bytes were
PROGRESS_EVERY_S = 0.1
FIRMWARE = "ADA_AFFL.ino, the published sketch (recognised from its serial text)"
NO_EEPROM = ("no eeprom.bin: the published firmware writes its 2 Hz EEPROM log but never "
             "reads it back or sends it; the firmware of issue 10 (MAVLink, our own) is "
             "the way to get it")
STOPPED = ("agreed", "timeout", "interrupted", "gave up")
_TEXT = bytes(range(0x20, 0x7F)) + b"\r\n\t"


@dataclass(frozen=True, slots=True)
class CaptureProgress:
    """A capture so far: what arrived and how far the vote is."""

    bytes: int
    seconds: float
    bytes_per_s: float  # over the last second
    lines: int
    blocks: int  # separators seen
    blocks_complete: int
    agreed: int  # samples decided by at least `blocks` copies
    disagreeing: int  # samples whose copies disagree with no majority (yet)
    block_lines: int
    sketch: SketchView
    done: bool


class Capture:
    """The vote over a capture as it arrives; :attr:`done` once it may stop."""

    def __init__(self, *, blocks: int = 2, block_lines: int = textdump.BLOCK_LINES,
                 start_s: float = 0.0) -> None:
        if not 1 <= blocks <= MAX_BLOCKS:
            raise ValueError(f"blocks must be in 1 .. {MAX_BLOCKS}, not {blocks!r}")
        self.blocks = blocks
        self.block_lines = block_lines
        self.raw = bytearray()
        self.voter = textdump.DumpVoter(block_lines=block_lines)
        self.monitor = SketchMonitor(start_s)
        self.start_s = start_s
        self.first_byte_s: float | None = None
        self.last_s = start_s
        self.result: textdump.DumpResult | None = None
        self.dump_start: tuple[float, int] | None = None  # (time, byte) of the dump's start
        self._voted_at = (-1, 0)  # (separators, lines) at the last vote

    def feed(self, data: bytes, now_s: float) -> None:
        """Bytes read at ``now_s``; votes again at each separator and every few lines."""
        if not data:
            return
        if self.first_byte_s is None:
            self.first_byte_s = now_s
        self.last_s = now_s
        self.raw += data
        self.voter.feed(data)
        self.monitor.feed(data, now_s)
        if self.dump_start is None and (self.voter.data_lines or self.voter.separators):
            self.dump_start = (now_s, len(self.raw) - len(data))
        seps, lines = len(self.voter.separators), self.voter.lines
        if seps and (seps != self._voted_at[0] or lines - self._voted_at[1] >= REVOTE_LINES):
            self.vote()

    def vote(self) -> None:
        """Vote over every line so far (``feed`` does so at each separator and every
        REVOTE_LINES lines; a capture that ends calls it once more)."""
        self._voted_at = (len(self.voter.separators), self.voter.lines)
        if not self.voter.separators:
            return
        try:
            self.result = self.voter.result()
        except DecodeError:  # a separator but no sample line yet
            self.result = None

    @property
    def done(self) -> bool:
        """Every sample has ``blocks`` copies and the copies decide it."""
        return decided(self.result, self.blocks)

    @property
    def kept(self) -> bool:
        """What is voted may be kept: every sample decided by two copies (one if asked)."""
        return decided(self.result, min(self.blocks, 2))

    def progress(self, now_s: float) -> CaptureProgress:
        r = self.result
        agreed = 0
        if r is not None and r.copies is not None:
            ok = r.copies >= self.blocks
            ok[list(r.unrecovered)] = False
            agreed = int(np.count_nonzero(ok))
        t0 = self.first_byte_s if self.first_byte_s is not None else now_s
        view = self.monitor.view(now_s)
        return CaptureProgress(len(self.raw), max(now_s - t0, 0.0), view.bytes_per_s,
                               self.voter.lines, len(self.voter.separators),
                               0 if r is None else r.blocks_complete, agreed,
                               0 if r is None else len(r.no_majority), self.block_lines,
                               view, self.done)


def decided(result: textdump.DumpResult | None, copies: int) -> bool:
    """Every sample recovered (one text has the majority, or two agreeing copies lead)
    from at least ``copies`` copies."""
    if result is None or result.unrecovered or result.copies is None:
        return False
    return bool(np.all(result.copies >= copies))


@dataclass(frozen=True, slots=True, eq=False)
class Recording:
    """A finished capture: the raw bytes, the vote, and why it stopped."""

    port: str
    raw: bytes
    result: textdump.DumpResult | None
    stopped: str  # one of STOPPED
    blocks: int
    seconds: float
    kept: bool
    lines: int
    separators: int
    view: SketchView  # what the sketch's output showed at the end
    dump_seconds: float = 0.0  # from the chunk with the first dump line to the end
    dump_bytes: int = 0
    block_lines: int = textdump.BLOCK_LINES
    timeout_s: float | None = None


def record(port: serial.SerialBase, name: str, *, blocks: int = 2,
           timeout_s: float | None = None, seen: bytes = b"",
           on_progress: Callable[[CaptureProgress], None] | None = None,
           clock: Callable[[], float] = time.monotonic) -> Recording:
    """Read ``port`` until the capture is done, ``timeout_s`` passed or Ctrl-C; ``seen``
    are bytes already read from it (they are part of the capture)."""
    start = clock()
    cap = Capture(blocks=blocks, start_s=start)
    cap.feed(seen, start)
    deadline = None if timeout_s is None else start + timeout_s
    next_progress = start
    stopped = "agreed"
    try:
        while not cap.done:
            now = clock()
            if deadline is not None and now >= deadline:
                stopped = "timeout"
                break
            if len(cap.voter.separators) >= blocks + GIVE_UP_AFTER or len(cap.raw) > MAX_BYTES:
                stopped = "gave up"
                break
            try:
                n = port.in_waiting
                data = port.read(n if n > 0 else 1)
            except (OSError, serial.SerialException) as exc:
                raise LinkError(name, f"port failed during the capture: {exc}") from None
            cap.feed(data, clock())
            if on_progress is not None and now >= next_progress:
                on_progress(cap.progress(now))
                next_progress = now + PROGRESS_EVERY_S
    except KeyboardInterrupt:
        stopped = "interrupted"
    cap.vote()  # the lines since the last vote count too
    end = clock()
    if on_progress is not None:
        on_progress(cap.progress(end))
    t0 = cap.first_byte_s if cap.first_byte_s is not None else start
    d_s, d_byte = cap.dump_start if cap.dump_start is not None else (end, len(cap.raw))
    return Recording(name, bytes(cap.raw), cap.result, stopped, blocks, end - t0, cap.kept,
                     cap.voter.lines, len(cap.voter.separators), cap.monitor.view(end),
                     end - d_s, len(cap.raw) - d_byte, cap.block_lines, timeout_s)


def _lines(indices: list[int], most: int = 6) -> str:
    """Sample indices as 1-based block line numbers, runs joined: ``lines 17, 1201-2560``."""
    runs: list[list[int]] = []
    for i in sorted(indices):
        if runs and i == runs[-1][1] + 1:
            runs[-1][1] = i
        else:
            runs.append([i, i])
    text = [f"{a + 1}" if a == b else f"{a + 1}-{b + 1}" for a, b in runs[:most]]
    more = f" and {len(runs) - most} more" if len(runs) > most else ""
    return ("line " if len(indices) == 1 else "lines ") + ", ".join(text) + more


def _what_was_wrong(rec: Recording) -> str:
    r, n, view = rec.result, rec.block_lines, rec.view
    if not rec.raw:
        return ("nothing arrived (an ADA running the published firmware prints nothing "
                "until its dive starts)")
    if r is None:
        if view.data_lines:
            return (f"{view.data_lines} dump lines but no block end ('----------'): the "
                    "lines cannot be placed in the block")
        if view.phase in ("diving", "surfacing"):
            return (f"the published firmware is still {view.phase} ({view.dummy_lines} "
                    f"'dummy', {view.up_lines} 'up' lines), its dump has not begun")
        head = rec.raw[:SNIFF_BYTES]
        text = [ln for ln in head.decode("latin-1").splitlines() if ln.strip()]
        if len(head.translate(None, _TEXT)) > 0.1 * len(head):
            return (f"{len(rec.raw)} bytes, not text: not the published firmware's dump "
                    "(wrong baud rate, or another device?)")
        first = repr(text[0][:40]) if text else "''"
        return (f"{len(rec.raw)} bytes of text ({first}), none of it the published "
                "firmware's dump")
    need = min(rec.blocks, 2)
    parts = []
    if r.no_majority:
        parts.append(f"its blocks disagree on {_lines(list(r.no_majority))} of {n} "
                     "and no further copy decided them")
    assert r.copies is not None
    short = [i for i in range(n) if r.copies[i] < need and i not in set(r.no_majority)]
    if short:
        few = "no copy" if all(r.copies[i] == 0 for i in short) else f"fewer than {need} copies"
        ends = f"{rec.separators} block end{'s' if rec.separators != 1 else ''}"
        verb = "has" if len(short) == 1 else "have"
        parts.append(f"{_lines(short)} of {n} {verb} {few} ({ends} arrived)")
    return "; ".join(parts)


def refusal(rec: Recording) -> str:
    """The one line that says why a capture is not kept (nothing is written)."""
    if rec.stopped == "timeout":
        how = f"capture stopped at --timeout {rec.timeout_s:g} s"
    elif rec.stopped == "gave up" and rec.separators >= rec.blocks + GIVE_UP_AFTER:
        how = f"capture gave up after {rec.separators} blocks"
    elif rec.stopped == "gave up":
        how = f"capture gave up after {MAX_BYTES >> 20} MiB"
    else:
        how = "capture interrupted" if rec.stopped == "interrupted" else "capture incomplete"
    return f"{how}: {_what_was_wrong(rec)}; nothing written"


def stats(rec: Recording) -> dict[str, Any]:
    """meta.json's ``capture`` object: the vote statistics (SPEC.md "Log folder")."""
    r = rec.result
    assert r is not None and r.copies is not None
    return {
        "bytes": len(rec.raw), "seconds": round(rec.seconds, 3),
        "dump_bytes": rec.dump_bytes, "dump_seconds": round(rec.dump_seconds, 3),
        "dump_bytes_per_s": round(rec.dump_bytes / max(rec.dump_seconds, 1e-6), 1),
        "stopped": rec.stopped, "blocks_asked": rec.blocks,
        "blocks_complete": r.blocks_complete, "blocks_partial": r.blocks_partial,
        "blocks_unaligned": r.blocks_unaligned, "separators": rec.separators,
        "lines": rec.lines, "votes": r.votes, "copies_min": int(r.copies.min()),
        "disagreeing_lines": [i + 1 for i in r.lines_voted],
        "lines_repaired": len(r.lines_voted), "noise_lines_skipped": r.noise_lines,
        "bad_lines": r.bad_lines, "eeprom": NO_EEPROM,
    }


def write_folder(out_dir: str | os.PathLike[str], rec: Recording, *,
                 overwrite: bool = False) -> Path:
    """The log folder of a kept capture: capture.txt, ram.bin, samples_40hz.parquet and
    meta.json. ram.bin is layout 2 (float64): it decodes to the very values the vote
    parsed (the parquet's); float32 would hold neighbours that print the same six
    decimals only while |value| < 8 (tests/test_capture.py)."""
    r = rec.result
    if not rec.kept or r is None:
        raise CaptureError(rec.port, refusal(rec))
    params = complete(PUBLISHED_BUILD)
    frame = textdump.to_frame(r)
    ram = ramlog.encode(ramlog.from_values(frame["z_m"], frame["gamma_deg"], layout=2,
                                           param_hash=param_hash(params)))
    meta = lf.build_meta(source="published", personality=PUBLISHED_PERSONALITY,
                         controller=controller_of(params).label, params=params, plan=None,
                         seed=None, firmware=FIRMWARE, capture=stats(rec))
    return write_log_folder(out_dir, {lf.CAPTURE_TXT: rec.raw, lf.RAM_BIN: ram},
                            {lf.SAMPLES_40HZ: frame}, meta, overwrite=overwrite)
