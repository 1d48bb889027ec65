"""The capture of the published firmware's dump: when it stops, what it keeps, what it refuses.

The bytes are the simulated published ADA's (the simulator's dive of the published
build, printed as the sketch prints it); :func:`record` reads them from a real
pseudo-terminal.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ada_ground.station.capture import Capture, decided, record, refusal
from ada_ground.station.link import open_port
from firmware_protocol import ramlog, textdump
from firmware_protocol.errors import DecodeError
from tests._ground import pty_sending
from tests.test_published_sim import dived

N = textdump.BLOCK_LINES


def _block() -> tuple[bytes, np.ndarray, np.ndarray]:
    ep = dived()[1]
    z, g = ep.ram()
    return ep.sketch.block, z, g


def _corrupt(block: bytes, line: int, new: bytes = b"7") -> bytes:
    """The block with the third decimal of data line ``line`` (0-based) turned into
    ``new`` (a digit keeps the line well-formed: a copy that disagrees)."""
    start = 0
    for _ in range(line):
        start = block.index(b"\n", start) + 1
    at = block.index(b".", start) + 3
    if block[at:at + 1] == new:
        new = b"8" if new == b"7" else b"7"
    return block[:at] + new + block[at + 1:]


def _feed(cap: Capture, data: bytes, chunk: int = 4096) -> bool:
    """Feed in chunks; True if the capture said it was done before the end."""
    for i in range(0, len(data), chunk):
        cap.feed(data[i:i + chunk], float(i))
        if cap.done:
            return i + chunk < len(data)
    return False


def test_two_agreeing_copies_stop_it_mid_way_through_the_next_block() -> None:
    block, z, g = _block()
    before = dived()[0]
    cap = Capture()
    assert not _feed(cap, before + block) and not cap.done  # one copy: not yet
    cap.feed(block[:len(block) // 2], 0.0)  # the second copy's first half...
    assert not cap.done
    _feed(cap, block[len(block) // 2:], 512)
    assert cap.done and cap.kept
    r = cap.result
    assert r.lines_voted == () and r.copies.min() == 2 and r.noise_lines == before.count(b"\n")
    assert np.array_equal(r.frame["z_m"], [float(f"{v:f}") for v in z])
    assert np.array_equal(r.frame["gamma_deg"], [float(f"{v:f}") for v in g])


def test_a_capture_joining_mid_block_stops_once_every_line_has_two_copies() -> None:
    block, _, _ = _block()
    cap = Capture()
    join = 2 * len(block) // 3
    stream = block[join:] + block * 3
    assert _feed(cap, stream, 256)  # done before the stream ends...
    assert len(cap.raw) < len(block[join:]) + 2 * len(block)  # ... within the 2nd block
    assert cap.result.unrecovered == () and cap.result.copies.min() == 2


def test_a_corrupted_character_in_one_of_three_blocks_is_voted_out() -> None:
    block, z, _ = _block()
    bad = _corrupt(block, 1234)
    cap = Capture()
    _feed(cap, block + bad)
    assert not cap.done and cap.result.no_majority == (1234,)  # two copies disagree: wait
    assert not cap.kept
    _feed(cap, block)
    assert cap.done and cap.result.lines_voted == (1234,)
    assert cap.result.frame["z_m"][1234] == float(f"{z[1234]:f}")


def test_more_copies_when_asked_and_one_when_asked() -> None:
    block, _, _ = _block()
    three = Capture(blocks=3)
    _feed(three, block * 3)
    assert not three.done and three.kept  # two agree: keepable, but three were asked
    _feed(three, block)
    assert three.done
    one = Capture(blocks=1)
    _feed(one, textdump.SEPARATOR_LINE.encode() + block)
    assert one.done and one.kept and len(one.result.unverified) == N


def _record_from(data: bytes, timeout_s: float, **kw):
    """:func:`record` on a pseudo-terminal whose other end writes ``data``."""
    with pty_sending(data, start=False) as (path, start), open_port(path) as port:
        start()
        return record(port, path, timeout_s=timeout_s, **kw)


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")
def test_record_stops_by_itself_and_keeps_the_raw_bytes() -> None:
    block, _, _ = _block()
    stream = dived()[0] + block * 3
    seen = []
    rec = _record_from(stream, 30.0, on_progress=seen.append)
    assert rec.stopped == "agreed" and rec.kept
    assert stream.startswith(rec.raw) and len(rec.raw) < len(stream)
    assert seen[-1].done and seen[-1].agreed == N and seen[0].bytes <= seen[-1].bytes


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")
def test_two_disagreeing_blocks_and_no_third_are_refused_at_the_timeout() -> None:
    block, _, _ = _block()
    up = textdump.UP_LINE.encode() * 3  # the capture began during the surfacing
    rec = _record_from(up + block + _corrupt(_corrupt(block, 17), 2047), 3.0)
    assert rec.stopped == "timeout" and not rec.kept
    assert refusal(rec) == (
        "capture stopped at --timeout 3 s: its blocks disagree on lines 18, 2048 of 2560 "
        "and no further copy decided them; nothing written")


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")
def test_a_dump_cut_mid_block_is_refused_at_the_timeout() -> None:
    block, _, _ = _block()
    cut = block.index(b"\n", len(block) // 2) + 1
    rec = _record_from(textdump.UP_LINE.encode() + block + block[:cut], 3.0)
    assert not rec.kept and not decided(rec.result, 2)
    n_cut = block[:cut].count(b"\n")
    assert refusal(rec) == (
        f"capture stopped at --timeout 3 s: lines {n_cut + 1}-2560 of 2560 have fewer "
        "than 2 copies (1 block end arrived); nothing written")


def test_ram_bin_layout_2_holds_the_voted_values_bit_for_bit() -> None:
    _, z, g = _block()
    printed = np.array([[float(f"{a:f}"), float(f"{b:f}")] for a, b in zip(z, g, strict=True)])

    def back(values: np.ndarray, layout: int) -> np.ndarray:
        image = ramlog.encode(ramlog.from_values(*values.T, layout=layout))
        return ramlog.decode(image).samples.astype(float)

    assert np.array_equal(back(printed, 2), printed)  # the parquet's values, bit for bit
    f32 = back(printed, 1)
    assert np.count_nonzero(f32 != printed) > N  # float32 neighbours of the decimals...
    assert [f"{a:f}" for a in f32.ravel()] == [f"{a:f}" for a in printed.ravel()]
    # ... which print alike only while |value| < 8 (float32 spacing < 1e-6): not for a
    # double the sketch could hold, e.g. 40.117190 (not a multiple of 1/256)
    assert f"{back(np.array([[0.0, 40.117190]]), 1)[0, 1]:f}" != "40.117190"
    assert f"{back(np.array([[0.0, 40.117190]]), 2)[0, 1]:f}" == "40.117190"


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 3 * 52_000), st.lists(st.integers(1, 30_000), min_size=1, max_size=40),
       st.integers(0, 2**31))
def test_the_vote_as_it_arrives_is_the_vote_of_the_whole_file(start, chunks, seed) -> None:
    block, _, _ = _block()
    data = bytearray((dived()[0][-3000:] + block * 4)[start:])
    rng = np.random.default_rng(seed)
    for pos in rng.integers(0, len(data), 30):  # line noise
        data[pos] = rng.choice(list(b"0123456789,.-x\n"))
    voter, pos = textdump.DumpVoter(), 0
    for c in chunks:
        voter.feed(bytes(data[pos:pos + c]))
        pos += c
    voter.feed(bytes(data[pos:]))
    try:
        whole = textdump.parse(bytes(data))
    except DecodeError as exc:
        with pytest.raises(DecodeError, match=exc.reason):
            voter.result()
        return
    part = voter.result()
    assert part.frame.equals(whole.frame) and np.array_equal(part.copies, whole.copies)
    assert (part.lines_voted, part.no_majority, part.blocks_complete, part.bad_lines) == (
        whole.lines_voted, whole.no_majority, whole.blocks_complete, whole.bad_lines)


def test_the_lines_since_the_last_vote_count_when_a_capture_ends() -> None:
    block, _, _ = _block()
    cap = Capture()
    cut = block.index(b"\n", len(block) // 2) + 1
    _feed(cap, textdump.UP_LINE.encode() + block + block[:cut], 100)  # many small reads
    stale = cap.result.copies.copy()  # voted at the separator, then every 512 lines
    cap.vote()
    assert (stale == 2).sum() < (cap.result.copies == 2).sum() == block[:cut].count(b"\n")
