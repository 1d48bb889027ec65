"""Serial text dump: captures mid-block, with noise, with corrupted copies; encoder; fuzz."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_protocol import DecodeError, EncodeError
from firmware_protocol import textdump as td

N = td.BLOCK_LINES
Z = np.round(np.linspace(0.0, 0.3, N) + 0.01 * np.sin(np.arange(N)), 6)
G = np.round(np.linspace(-57.5, 47.97, N), 6)
BLOCK = td.render_block(Z, G)
LINES = BLOCK.split("\n")


def _expect(frame, idx=slice(None)) -> None:
    assert np.array_equal(frame["z_m"].to_numpy()[idx], Z[idx])  # six decimals: exact
    assert np.array_equal(frame["gamma_deg"].to_numpy()[idx], G[idx])


def test_render_block_by_hand() -> None:
    text = td.render_block([0.25, -0.5, 0.0], [-57.5, 1.0, 47.96875])
    assert text == ("0.250000, -57.500000\n-0.500000, 1.000000\n0.000000, 47.968750\n"
                    "----------\r\n")
    assert td.encode([0.25], [1.0], repeats=2) == b"0.250000, 1.000000\n----------\r\n" * 2


def test_clean_repeated_blocks() -> None:
    r = td.parse(BLOCK * 3, first_line_complete=True)
    assert (r.blocks_complete, r.recovered, r.unrecovered, r.lines_voted) == (2, N, (), ())
    assert list(r.frame.columns) == ["t_s", "z_m", "gamma_deg"]
    assert r.frame["t_s"].iloc[10] == pytest.approx(0.25)
    _expect(r.frame)


def test_capture_starting_mid_block_and_mid_line() -> None:
    start = BLOCK.index("\n", 30_000) - 7  # inside a line in the second half of a block
    capture = BLOCK[start:] + BLOCK
    r = td.parse(capture)
    assert r.blocks_complete == 1 and r.blocks_partial == 1
    assert r.unrecovered == () and r.lines_voted == ()
    _expect(r.frame)
    # the partial block alone (no complete block): its lines still land at their index
    r = td.parse(BLOCK[start:] + "1.0000")
    cut = BLOCK[:start].count("\n") + 1  # first whole line of the partial block
    assert r.blocks_complete == 0 and r.never_seen == tuple(range(cut))
    assert r.unverified == tuple(range(cut, N))
    _expect(r.frame, slice(cut, None))


def test_dive_noise_before_dump_is_skipped() -> None:
    noise = td.DUMMY_LINE * 500 + td.UP_LINE * 40
    r = td.parse(noise + BLOCK + BLOCK[:2000])
    assert r.noise_lines == 540 and r.unrecovered == ()
    assert r.blocks_partial == 2  # the block after the noise (no separator before) + tail
    _expect(r.frame)


def _corrupt_line(block: str, index: int, new: str) -> str:
    lines = block.split("\n")
    lines[index] = new
    return "\n".join(lines)


def test_corruption_in_one_of_three_copies_is_outvoted() -> None:
    bad = _corrupt_line(BLOCK, 7, "9.999999, 1.000000")  # digit flips: still well-formed
    bad = _corrupt_line(bad, 1000, "0.1#3456, 2.0")  # garbage: a bad line
    capture = BLOCK[5000:] + BLOCK + bad + BLOCK + BLOCK[:3000]
    r = td.parse(capture)
    assert r.lines_voted == (7,)
    assert r.unrecovered == ()
    assert r.bad_lines >= 2  # the dropped first line and the garbage line
    _expect(r.frame)


def test_two_disagreeing_copies_are_reported_not_guessed() -> None:
    bad = _corrupt_line(BLOCK, 42, "1.111111, 1.111111")
    r = td.parse(td.SEPARATOR_LINE + BLOCK + bad)
    assert r.no_majority == (42,) and r.unrecovered == (42,) and r.unverified == ()
    assert np.isnan(r.frame["z_m"].iloc[42])
    _expect(r.frame, slice(43, None))


def test_merged_line_in_a_block_keeps_alignment_on_both_sides() -> None:
    merged = BLOCK.replace(LINES[100] + "\n", LINES[100], 1)  # lost LF: 2559 lines
    r = td.parse(td.SEPARATOR_LINE + merged + merged)
    assert r.blocks_complete == 2  # the merged line stands for two samples
    assert r.never_seen == (100, 101)  # ... which it carries in neither copy
    _expect(r.frame, slice(0, 100))
    _expect(r.frame, slice(102, None))
    r = td.parse(td.SEPARATOR_LINE + merged + BLOCK)
    assert r.unrecovered == ()


@pytest.mark.parametrize("seed", range(3))
def test_random_bit_flips_in_five_copies(seed: int) -> None:
    rng = np.random.default_rng(seed)
    capture = bytearray((BLOCK[17_000:] + BLOCK * 5).encode())
    n = int(1e-4 * 8 * len(capture))  # bit error rate 1e-4: ~40 flips per block
    for pos, bit in zip(rng.integers(0, len(capture), n), rng.integers(0, 8, n), strict=True):
        capture[pos] ^= 1 << int(bit)
    r = td.parse(bytes(capture))
    assert r.blocks_complete >= 4 and r.unrecovered == ()
    assert len(r.lines_voted) > 10  # corrupted copies were out-voted
    _expect(r.frame)


def test_corrupted_separator_is_still_a_separator() -> None:
    r = td.parse(td.SEPARATOR_LINE + BLOCK.replace("----------", "---,------") + BLOCK)
    assert r.blocks_complete == 2 and r.unrecovered == ()


def test_lost_separator_splits_by_bad_line() -> None:
    glued = BLOCK.replace("\n----------\r\n", "----------\r\n")  # last line + separator merged
    r = td.parse(td.SEPARATOR_LINE + glued + BLOCK)
    assert r.unrecovered == ()  # index 2559 comes from the second copy


def test_unaligned_and_empty_inputs() -> None:
    short = BLOCK.replace(LINES[5] + "\n", "", 1)  # a whole line lost, no trace
    r = td.parse(td.SEPARATOR_LINE + short + BLOCK)
    assert r.blocks_unaligned == 1 and r.blocks_complete == 1 and r.unrecovered == ()
    with pytest.raises(DecodeError, match="no '----------' separator"):
        td.parse("dummy\r\n" * 10)
    with pytest.raises(DecodeError, match="no sample line"):
        td.parse("dummy\r\n----------\r\nup, up, up you go\r\n")
    with pytest.raises(DecodeError, match="expected text"):
        td.parse(12)  # type: ignore[arg-type]


def test_encoder_errors() -> None:
    with pytest.raises(EncodeError, match="finite"):
        td.render_block([np.nan], [0.0])
    with pytest.raises(EncodeError, match="below 1e15"):
        td.render_block([1e39], [0.0])
    with pytest.raises(EncodeError, match="repeats"):
        td.encode([0.0], [0.0], repeats=0)


values = st.lists(st.tuples(st.floats(-1e4, 1e4, width=32), st.floats(-1e4, 1e4, width=32)),
                  min_size=1, max_size=40)


@given(values, st.integers(1, 4), st.integers(0, 2000))
def test_round_trip_any_start(pairs, repeats: int, cut: int) -> None:
    z, g = (np.array(c, dtype=np.float32) for c in zip(*pairs, strict=True))
    block = td.render_block(z, g)
    capture = (block[cut % len(block):] + block * repeats)
    r = td.parse(capture, block_lines=len(pairs))
    assert r.no_majority == ()
    seen = np.setdiff1d(np.arange(len(pairs)), r.never_seen)
    assert np.all(np.abs(r.frame["z_m"].to_numpy()[seen] - z[seen]) <= 5.1e-7 + 1e-7 * abs(
        z[seen]))
    assert np.all(np.abs(r.frame["gamma_deg"].to_numpy()[seen] - g[seen]) <= 5.1e-7
                  + 1e-7 * abs(g[seen]))
    if repeats >= 2:
        assert r.never_seen == ()


SMALL = td.render_block(Z[:20], G[:20])
chars = st.sampled_from(list("0123456789.,- \r\n-duUpmy") + ["\n", "----------\r\n"])


@settings(max_examples=2000, deadline=None)
@given(st.one_of(
    st.lists(chars, max_size=200).map("".join),
    st.binary(max_size=300),
    st.tuples(st.integers(0, 3 * len(SMALL)), st.integers(0, 255), st.integers(0, 30)).map(
        lambda t: (SMALL * 3)[:t[0]] + chr(t[1]) * t[2] + (SMALL * 3)[t[0]:]),
))
def test_fuzz_parse_raises_only_decode_error(text) -> None:
    try:
        r = td.parse(text, block_lines=20)
    except DecodeError:
        return
    assert len(r.frame) == 20 and r.recovered + len(r.unrecovered) == 20
