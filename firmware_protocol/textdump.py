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

:class:`DumpVoter` is the same vote fed as a capture arrives (a capture that stops by
itself once its blocks agree); :func:`parse` is a voter fed at once.
"""

from __future__ import annotations

import math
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
    copies: npt.NDArray[np.int64] | None = None  # votes per sample index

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


KINDS = ("separator", "noise", "data", "bad")


def kind_of(line: str) -> str:
    """How the parser reads one line (without its line end): ``separator``, ``noise``
    (``dummy``, ``up, up, up you go``), ``data`` or ``bad``."""
    return KINDS[_kind(line)]


def _bad_weight(length: int, prev: float, nxt: float) -> tuple[int, bool]:
    """(lines it stands for, sure) of a bad line of ``length`` characters between data
    lines of lengths ``prev`` and ``nxt`` (0: none): about as long, one garbled line;
    about k times as long, k lines merged by a lost LF; else unsure."""
    near = [x for x in (prev, nxt) if x > 0]
    if not near:
        return 1, False
    r = length / (sum(near) / len(near))
    if 0.8 <= r <= 1.25:
        return 1, True
    if r > 1.25 and abs(r - round(r)) <= 0.3:
        return round(r), True
    return 1, False


_Votes = list[tuple[int, str]]  # (sample index, line text)


def _segment(seg: list[tuple[int, str]], ws: list[tuple[int, bool]], has_start: bool,
             has_end: bool, block_lines: int) -> tuple[_Votes, int, int, int]:
    """The votes of the lines between two separators (or before the first / after the
    last): (votes, complete, partial, unaligned) as step 3 of the module doc says."""
    n = len(seg)
    votes: _Votes = []
    if has_start and has_end and all(ok for _, ok in ws) and sum(w for w, _ in ws) == block_lines:
        pos = 0  # a whole block: merged lines take the samples they swallowed
        for (k, line), (w, _) in zip(seg, ws, strict=True):
            if k == _DATA:
                votes.append((pos, line))
            pos += w
        return votes, 1, 0, 0
    # otherwise align from each separator up to the first line that may have
    # changed the count (noise, unsure or merged)
    stops = [j for j, (w, ok) in enumerate(ws) if not ok or w != 1]
    if has_start and has_end and not stops:
        return votes, 0, 0, int(n > 0)
    if has_start:
        for j in range(min(stops[0] if stops else n, block_lines)):
            if seg[j][0] == _DATA:
                votes.append((j, seg[j][1]))
    if has_end:
        for j in range(max(stops[-1] + 1 if stops else 0, n - block_lines), n):
            if seg[j][0] == _DATA:
                votes.append((block_lines - (n - j), seg[j][1]))
    return votes, 0, int(bool(votes)), 0


_NEVER, _NO_MAJORITY, _AGREED, _VOTED = range(4)
_NAN2 = (math.nan, math.nan)


def _decide(counter: Counter[str]) -> tuple[int, int, tuple[float, float]]:
    """(verdict, copies, (z, gamma)) of one sample's votes (step 4 of the module doc)."""
    total = sum(counter.values())
    if not total:
        return _NEVER, 0, _NAN2
    if len(counter) == 1:
        line, top = next(iter(counter.items()))
        runner_up = 0
    else:
        (line, top), (_, runner_up) = counter.most_common(2)
    if 2 * top <= total and not (top >= 2 and top > runner_up):
        return _NO_MAJORITY, total, _NAN2
    zs, gs = line.split(", ")
    return (_VOTED if len(counter) > 1 else _AGREED), total, (float(zs), float(gs))


class DumpVoter:
    """:func:`parse`, incrementally: :meth:`feed` captured text as it arrives and ask
    :meth:`result` at any time; it equals ``parse`` of everything fed so far (``parse``
    is this class fed at once). Lines are classified once; a segment's votes are
    counted once, when its closing separator and the lengths its bad lines are weighed
    against have arrived; only the open segment is recounted by each :meth:`result`."""

    def __init__(self, *, block_lines: int = BLOCK_LINES,
                 first_line_complete: bool = False) -> None:
        if not isinstance(block_lines, int) or block_lines < 1:
            raise DecodeError(FORMAT, 0, f"block_lines must be a positive integer, "
                              f"got {block_lines!r}")
        self.block_lines = block_lines
        self._first_complete = first_line_complete
        self.chars = 0  # characters (bytes) fed
        self._tail: list[str] = []  # the text after the last LF: a line still arriving
        self._lines: list[tuple[int, str]] = []
        self._w: list[tuple[int, bool] | None] = []  # None: a bad line awaiting its next
        self._prev: list[float] = []  # length of the data line before each line
        self._pending: list[int] = []  # bad lines whose next data line has not arrived
        self._last_len = 0.0
        self.separators: list[int] = []  # line numbers of the separators
        self.data_lines = self.noise_lines = self.bad_lines = 0
        self._votes: list[Counter[str]] = [Counter() for _ in range(block_lines)]
        self._committed = 0  # segments whose votes are in _votes
        self._counts = [0, 0, 0]  # complete, partial, unaligned of those segments
        self._decided: dict[int, tuple[int, int, tuple[float, float]]] = {}  # of _votes

    @property
    def lines(self) -> int:
        """Complete lines fed so far."""
        return len(self._lines)

    def feed(self, data: str | bytes) -> int:
        """Add captured text (str, or bytes read as Latin-1); returns the lines completed."""
        if isinstance(data, bytes | bytearray | memoryview):
            data = bytes(data).decode("latin-1")
        if not isinstance(data, str):
            raise DecodeError(FORMAT, 0, f"expected text, got {type(data).__name__}")
        self.chars += len(data)
        if "\n" not in data:
            self._tail.append(data)
            return 0
        pieces = data.split("\n")
        pieces[0] = "".join([*self._tail, pieces[0]])
        self._tail = [pieces.pop()]
        for raw in pieces:
            self._add(raw[:-1] if raw.endswith("\r") else raw)
        self._commit()
        return len(pieces)

    def _add(self, line: str) -> None:
        i = len(self._lines)
        kind = _kind(line)
        if i == 0 and kind == _DATA and not self._first_complete:
            kind = _BAD  # the tail of a line can look whole ("12.3" -> "2.3")
        self._lines.append((kind, line))
        self._prev.append(self._last_len)
        if kind == _DATA:
            n = float(len(line))
            for b in self._pending:
                self._w[b] = _bad_weight(len(self._lines[b][1]), self._prev[b], n)
            self._pending.clear()
            self._w.append((1, True))
            self._last_len = n
            self.data_lines += 1
        elif kind == _BAD:
            self._w.append(None)
            self._pending.append(i)
            self.bad_lines += 1
        else:
            self._w.append((1, False))
            if kind == _SEP:
                self.separators.append(i)
            else:
                self.noise_lines += 1

    def _weights(self, lo: int, hi: int) -> list[tuple[int, bool]]:
        """Weights of lines lo..hi-1; a bad line with no data line after it yet is
        weighed against the one before only (as parse does at the end of a capture)."""
        return [w if w is not None else _bad_weight(len(self._lines[i][1]), self._prev[i], 0.0)
                for i, w in zip(range(lo, hi), self._w[lo:hi], strict=True)]

    def _bounds(self, k: int) -> tuple[int, int]:
        lo = self.separators[k - 1] if k > 0 else -1
        hi = self.separators[k] if k < len(self.separators) else len(self._lines)
        return lo, hi

    def _count(self, k: int) -> tuple[_Votes, int, int, int]:
        lo, hi = self._bounds(k)
        return _segment(self._lines[lo + 1:hi], self._weights(lo + 1, hi), k > 0,
                        k < len(self.separators), self.block_lines)

    def _commit(self) -> None:
        while self._committed < len(self.separators):
            _, hi = self._bounds(self._committed)
            if self._pending and self._pending[0] < hi:
                return  # a bad line of this segment still awaits its next data line
            votes, *counts = self._count(self._committed)
            for idx, line in votes:
                self._votes[idx][line] += 1
                self._decided.pop(idx, None)
            self._counts = [a + b for a, b in zip(self._counts, counts, strict=True)]
            self._committed += 1

    def _decide_with(self, i: int, more: list[str]) -> tuple[int, int, tuple[float, float]]:
        """The decision for sample ``i`` with the open segments' votes ``more``; the
        common case (every copy the same text) without building a Counter."""
        held = self._votes[i]
        first = more[0]
        if len(held) <= 1 and (not held or first in held) and more.count(first) == len(more):
            zs, gs = first.split(", ")
            return _AGREED, len(more) + held.get(first, 0), (float(zs), float(gs))
        return _decide(held + Counter(more))

    def result(self) -> DumpResult:
        """The vote over everything fed so far (DecodeError as :func:`parse`)."""
        if not self.separators:
            raise DecodeError(FORMAT, self.chars, f"no {SEPARATOR!r} separator line: "
                              "cannot align the samples")
        extra: dict[int, list[str]] = {}
        counts = list(self._counts)
        for k in range(self._committed, len(self.separators) + 1):
            votes, *more = self._count(k)
            counts = [a + b for a, b in zip(counts, more, strict=True)]
            for idx, line in votes:
                extra.setdefault(idx, []).append(line)
        n = self.block_lines
        z, g = np.full(n, np.nan), np.full(n, np.nan)
        copies = np.zeros(n, dtype=np.int64)
        voted, no_majority, never, single = [], [], [], []
        for i in range(n):
            if i in extra:
                d = self._decide_with(i, extra[i])
            else:
                d = self._decided.get(i)
                if d is None:
                    d = self._decided[i] = _decide(self._votes[i])
            verdict, total, values = d
            copies[i] = total
            if verdict == _NEVER:
                never.append(i)
                continue
            if verdict == _NO_MAJORITY:
                no_majority.append(i)
                continue
            if verdict == _VOTED:
                voted.append(i)
            if total == 1:
                single.append(i)
            z[i], g[i] = values
        if not copies.any():
            raise DecodeError(FORMAT, self.chars, "no sample line could be aligned to a block")
        frame = pd.DataFrame({"t_s": np.arange(n) * PERIOD_S, "z_m": z, "gamma_deg": g})
        return DumpResult(frame, counts[0], counts[1], counts[2], self.noise_lines,
                          self.bad_lines, int(copies.sum()), tuple(voted), tuple(no_majority),
                          tuple(never), tuple(single), copies)


def parse(text: str | bytes, *, block_lines: int = BLOCK_LINES,
          first_line_complete: bool = False) -> DumpResult:
    """Recover the RAM samples from a capture (str, or bytes read as Latin-1)."""
    voter = DumpVoter(block_lines=block_lines, first_line_complete=first_line_complete)
    voter.feed(text)
    return voter.result()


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
