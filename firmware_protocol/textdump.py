"""The published firmware's serial text dump: parser with majority voting, and encoder.

After a dive the sketch prints its 2560 RAM samples (doubles) forever at 9600 baud,
one line each (``printf("%f, %f\\n", z, gamma)``, LF), then ``----------`` (println,
CRLF); during the dive it prints ``dummy`` each loop and ``up, up, up you go`` at each
surfacing step.

Parsing (SPEC.md "Log formats"):

1. Split at LF, drop one trailing CR. The text after the last LF is a partial line and
   is dropped; a first line that looks like data is treated as bad unless
   ``first_line_complete`` (a capture usually starts in the middle of a line, and the
   tail of a line can look whole: "12.345678" -> "2.345678"). Each line is a
   *separator* (no digits, at least seven ``-``, at most 14 characters, so a bit flip
   in it is tolerated), *noise*
   (``dummy`` / ``up, up, up you go``), *data* (``-?D+.DDDDDD, -?D+.DDDDDD``) or *bad*.
2. A bad line stands for k samples when it is about k times as long as its data
   neighbours (k = 1: a garbled line; k >= 2: lines merged by a lost or flipped LF;
   a single bit flip never makes an LF out of a dump character); otherwise it is
   *unsure*.
3. Separators cut the lines into segments. A segment between two separators whose
   lines stand for exactly 2560 samples, none unsure, is a complete block. Otherwise
   lines are aligned from the separator before (forward, sample k) up to the first
   noise, unsure or merged line, and from the separator after (backward, sample
   2560 - (n - j)) down to the last one. A two-sided segment of the wrong length
   without any such line cannot be placed and is skipped (``blocks_unaligned``). The
   segment before the first separator (the block the capture started in, often after
   the dive's noise) is aligned backward, the one after the last separator forward.
4. Every aligned data line votes for its text at its sample index. A sample is
   recovered when one text has more than half of its votes, or failing that when at
   least two copies agree and no other text has as many (two independent corruptions
   rarely produce the same text); ``lines_voted`` lists the
   samples where copies disagreed and the majority decided, ``no_majority`` those
   where no text won, ``never_seen`` those with no vote, ``unverified`` those
   recovered from a single copy.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pandas as pd

from firmware_protocol._layout import as_column
from firmware_protocol.errors import DecodeError, EncodeError

FORMAT = "textdump"
BLOCK_LINES = 2560
PERIOD_S = 0.025
SEPARATOR = "----------"
DUMMY = "dummy"
UP = "up, up, up you go"
SEPARATOR_LINE = SEPARATOR + "\r\n"
DUMMY_LINE = DUMMY + "\r\n"
UP_LINE = UP + "\r\n"
_DATA_RE = re.compile(r"-?\d+\.\d{6}, -?\d+\.\d{6}")
_DIGITS = frozenset("0123456789")
_SEP, _NOISE, _DATA, _BAD = 0, 1, 2, 3


@dataclass(frozen=True, slots=True, eq=False)
class DumpResult:
    """What :func:`parse` recovered: the 40 Hz frame (NaN where unrecovered) and counts."""

    frame: pd.DataFrame
    blocks_complete: int
    blocks_partial: int
    blocks_unaligned: int
    noise_lines: int
    bad_lines: int
    votes: int
    lines_voted: tuple[int, ...]
    no_majority: tuple[int, ...]
    never_seen: tuple[int, ...]
    unverified: tuple[int, ...] = ()

    @property
    def unrecovered(self) -> tuple[int, ...]:
        """Sample indices without a value: no majority or never seen."""
        return tuple(sorted(self.no_majority + self.never_seen))

    @property
    def recovered(self) -> int:
        return len(self.frame) - len(self.unrecovered)

    @property
    def blocks_seen(self) -> int:
        return self.blocks_complete + self.blocks_partial


def _kind(line: str) -> int:
    if line == DUMMY or line == UP:
        return _NOISE
    if _DATA_RE.fullmatch(line):
        return _DATA
    if len(line) <= 14 and line.count("-") >= 7 and not _DIGITS.intersection(line):
        return _SEP
    return _BAD


def _lines(text: str, first_line_complete: bool) -> list[tuple[int, str]]:
    pieces = text.split("\n")[:-1]  # after the last LF: partial (or empty)
    out = []
    for i, raw in enumerate(pieces):
        line = raw[:-1] if raw.endswith("\r") else raw
        kind = _kind(line)
        if i == 0 and kind == _DATA and not first_line_complete:
            kind = _BAD  # the tail of a line can look whole ("12.3" -> "2.3")
        out.append((kind, line))
    return out


def _weights(lines: list[tuple[int, str]]) -> list[tuple[int, bool]]:
    """(lines it stands for, sure) per line. A bad line as long as its data neighbours is
    one garbled line; about k times as long, k lines merged by a lost LF; else unsure."""
    n = len(lines)
    prev = [0.0] * n
    nxt = [0.0] * n
    last = 0.0
    for i, (k, line) in enumerate(lines):
        prev[i] = last
        if k == _DATA:
            last = float(len(line))
    last = 0.0
    for i in range(n - 1, -1, -1):
        nxt[i] = last
        if lines[i][0] == _DATA:
            last = float(len(lines[i][1]))
    out = []
    for i, (k, line) in enumerate(lines):
        if k == _DATA:
            out.append((1, True))
            continue
        if k != _BAD:
            out.append((1, False))
            continue
        near = [x for x in (prev[i], nxt[i]) if x > 0]
        if not near:
            out.append((1, False))
            continue
        r = len(line) / (sum(near) / len(near))
        if 0.8 <= r <= 1.25:
            out.append((1, True))
        elif r > 1.25 and abs(r - round(r)) <= 0.3:
            out.append((round(r), True))
        else:
            out.append((1, False))
    return out


def parse(text: str | bytes, *, block_lines: int = BLOCK_LINES,
          first_line_complete: bool = False) -> DumpResult:
    """Recover the RAM samples from a capture (str, or bytes read as Latin-1)."""
    if isinstance(text, bytes | bytearray | memoryview):
        text = bytes(text).decode("latin-1")
    if not isinstance(text, str):
        raise DecodeError(FORMAT, 0, f"expected text, got {type(text).__name__}")
    if not isinstance(block_lines, int) or block_lines < 1:
        raise DecodeError(FORMAT, 0, f"block_lines must be a positive integer, "
                          f"got {block_lines!r}")
    lines = _lines(text, first_line_complete)
    seps = [i for i, (k, _) in enumerate(lines) if k == _SEP]
    if not seps:
        raise DecodeError(FORMAT, len(text), f"no {SEPARATOR!r} separator line: "
                          "cannot align the samples")
    weights = _weights(lines)
    votes: list[Counter[str]] = [Counter() for _ in range(block_lines)]
    complete = partial = unaligned = 0
    bounds = [-1, *seps, len(lines)]
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        seg = lines[lo + 1:hi]
        ws = weights[lo + 1:hi]
        n = len(seg)
        has_start, has_end = lo >= 0, hi < len(lines)
        sure = all(ok for _, ok in ws)
        if has_start and has_end and sure and sum(w for w, _ in ws) == block_lines:
            pos = 0  # a whole block: merged lines take the samples they swallowed
            for (k, line), (w, _) in zip(seg, ws, strict=True):
                if k == _DATA:
                    votes[pos][line] += 1
                pos += w
            complete += 1
            continue
        # otherwise align from each separator up to the first line that may have
        # changed the count (noise, unsure or merged)
        stops = [j for j, (w, ok) in enumerate(ws) if not ok or w != 1]
        if has_start and has_end and not stops:
            unaligned += n > 0
            continue
        used = 0
        if has_start:
            for j in range(min(stops[0] if stops else n, block_lines)):
                if seg[j][0] == _DATA:
                    votes[j][seg[j][1]] += 1
                    used += 1
        if has_end:
            for j in range(max(stops[-1] + 1 if stops else 0, n - block_lines), n):
                if seg[j][0] == _DATA:
                    votes[block_lines - (n - j)][seg[j][1]] += 1
                    used += 1
        partial += used > 0
    z = np.full(block_lines, np.nan)
    g = np.full(block_lines, np.nan)
    voted, no_majority, never, single = [], [], [], []
    total_votes = 0
    for i, counter in enumerate(votes):
        total = sum(counter.values())
        total_votes += total
        if not total:
            never.append(i)
            continue
        ranked = counter.most_common(2)
        line, top = ranked[0]
        runner_up = ranked[1][1] if len(ranked) > 1 else 0
        if 2 * top <= total and not (top >= 2 and top > runner_up):
            no_majority.append(i)
            continue
        if len(counter) > 1:
            voted.append(i)
        if total == 1:
            single.append(i)
        zs, gs = line.split(", ")
        z[i], g[i] = float(zs), float(gs)
    if total_votes == 0:
        raise DecodeError(FORMAT, len(text), "no sample line could be aligned to a block")
    frame = pd.DataFrame({"t_s": np.arange(block_lines) * PERIOD_S, "z_m": z, "gamma_deg": g})
    noise = sum(k == _NOISE for k, _ in lines)
    bad = sum(k == _BAD for k, _ in lines)
    return DumpResult(frame, complete, partial, unaligned, noise, bad, total_votes,
                      tuple(voted), tuple(no_majority), tuple(never), tuple(single))


def decode(data: bytes, **kw: object) -> DumpResult:
    """:func:`parse` of captured bytes (Latin-1, so any byte is a character)."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise DecodeError(FORMAT, 0, f"expected bytes, got {type(data).__name__}")
    return parse(bytes(data), **kw)  # type: ignore[arg-type]


def to_frame(result: DumpResult) -> pd.DataFrame:
    """The 40 Hz frame ``t_s, z_m, gamma_deg`` (t_s = index * 0.025; NaN = unrecovered)."""
    return result.frame.copy()


def render_block(z_m: npt.ArrayLike, gamma_deg: npt.ArrayLike) -> str:
    """One dump block as the sketch prints it: each (double) pair as ``%f, %f`` + LF,
    then the CRLF separator. Pass float32 values to mimic a float RAM array."""
    z = as_column(FORMAT, "z_m", z_m)
    g = as_column(FORMAT, "gamma_deg", gamma_deg, z.shape[0])
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(g))):
        raise EncodeError(FORMAT, "values must be finite (the parser reads nan as noise)")
    if z.size and max(np.max(np.abs(z)), np.max(np.abs(g))) >= 1e15:
        raise EncodeError(FORMAT, "values must be below 1e15 (six decimals stay exact)")
    body = "".join(f"{a:.6f}, {b:.6f}\n" for a, b in zip(z.tolist(), g.tolist(), strict=True))
    return body + SEPARATOR_LINE


def encode(z_m: npt.ArrayLike, gamma_deg: npt.ArrayLike, repeats: int = 1) -> bytes:
    """``repeats`` identical blocks as ASCII bytes (what a clean capture would hold)."""
    if not isinstance(repeats, int) or repeats < 1:
        raise EncodeError(FORMAT, f"repeats must be a positive integer, got {repeats!r}")
    return (render_block(z_m, gamma_deg) * repeats).encode("ascii")
