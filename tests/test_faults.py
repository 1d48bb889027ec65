"""The faulty link: spec strings, measured rates, replay, frame drops, the pyserial wrapper."""

from __future__ import annotations

import math
import random
import time

import pytest
import serial
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink2

from ada_ground.errors import FaultSpecError, UsageError
from ada_ground.link.faults import FaultInjector, WireFaults
from ada_ground.link.faultspec import FaultSpec, parse_faults
from ada_ground.ports.faulty import FaultySerial, LinkDisconnected, open_port, split_faults_url

MB = 10**6


def _within(count: int, n: int, p: float, sigmas: float = 5.0) -> bool:
    """``count`` successes of ``n`` trials is within ``sigmas`` of a Binomial(n, p)."""
    return abs(count - n * p) <= sigmas * math.sqrt(n * p * (1 - p))


def _noise(n: int, seed: int = 0) -> bytes:
    return random.Random(seed).randbytes(n)


# -- spec strings ------------------------------------------------------------------------


def test_spec_string_round_trips() -> None:
    text = (
        "corrupt=0.01,drop=0.001,burst=0.001:20,dup=0.01,"
        "delay_ms=20,jitter_ms=5,disconnect_after=5000,seed=3"
    )
    spec = parse_faults(text)
    assert spec == FaultSpec(
        corrupt=0.01, drop=0.001, burst_rate=0.001, burst_len=20, dup=0.01,
        delay_ms=20, jitter_ms=5, disconnect_after=5000, seed=3,
    )
    assert str(spec) == text
    assert parse_faults(str(spec)) == spec
    assert parse_faults("") == FaultSpec() and parse_faults("none").is_clean
    assert parse_faults("frame_drop=0.05").frame_mode and not spec.frame_mode


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ("corrupt=2", "corrupt", "[0, 1]"),
        ("corrupt=-0.1", "corrupt", "[0, 1]"),
        ("drop=abc", "drop", "[0, 1]"),
        ("burst=0.1", "burst", "RATE:LEN"),
        ("burst=0.1:0", "burst", "[1, 1000000]"),
        ("dup=nan", "dup", "[0, 1]"),
        ("delay_ms=-5", "delay_ms", "[0, 600000]"),
        ("jitter_ms=inf", "jitter_ms", "[0, 600000]"),
        ("disconnect_after=1.5", "disconnect_after", "integer"),
        ("disconnect_at_s=-1", "disconnect_at_s", "seconds"),
        ("seed=-1", "seed", "integer"),
        ("frames=yes", "frames", "0 or 1"),
        ("corupt=0.1", "corupt", "unknown key"),
        ("corrupt", "corrupt", "needs a value"),
        ("corrupt=0.1,corrupt=0.2", "corrupt", "given twice"),
    ],
)
def test_bad_spec_names_key_and_range(text: str, key: str, words: str) -> None:
    with pytest.raises(FaultSpecError) as info:
        parse_faults(text)
    assert isinstance(info.value, UsageError)
    assert info.value.key == key
    assert words in str(info.value) and str(info.value).startswith(f"fault spec: {key}: ")
    assert "\n" not in str(info.value)


def test_direct_construction_is_validated_too() -> None:
    with pytest.raises(FaultSpecError, match="corrupt"):
        FaultSpec(corrupt=1.5)


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="corupt_dlysmajibfes=,:.0123456789e-+na ", max_size=60))
def test_parser_raises_only_fault_spec_errors(text: str) -> None:
    try:
        spec = parse_faults(text)
    except FaultSpecError:
        return
    assert parse_faults(str(spec)) == spec


# -- measured rates ----------------------------------------------------------------------


def test_corruption_rate_over_a_million_bytes() -> None:
    data = _noise(MB)
    out = FaultInjector(parse_faults("corrupt=0.01,seed=1")).feed(data, 0.0)
    assert len(out) == MB
    changed = sum(a != b for a, b in zip(data, out, strict=True))
    assert abs(changed / MB - 0.01) <= 0.0005  # 1 % ± 0.05 % (5 sigma)
    # one bit per corrupted byte
    flips = [bin(a ^ b).count("1") for a, b in zip(data, out, strict=True) if a != b]
    assert set(flips) == {1}


def test_drop_and_burst_rates() -> None:
    inj = FaultInjector(parse_faults("drop=0.001,seed=2"))
    out = inj.feed(_noise(MB), 0.0)
    assert _within(MB - len(out), MB, 0.001)
    assert inj.stats.bytes_dropped == MB - len(out)

    inj = FaultInjector(parse_faults("burst=0.0005:20,seed=2"))
    out = inj.feed(_noise(MB), 0.0)
    lost = MB - len(out)
    # a burst starting inside another is absorbed: lost fraction = rL / (1 + rL)
    expected = 0.0005 * 20 / (1 + 0.0005 * 20)
    assert abs(lost / MB - expected) <= 5 * 20 * math.sqrt(0.0005 / MB)
    assert lost % 20 == 0 or inj.stats.bytes_burst_lost == lost


def test_duplicated_chunks_rate() -> None:
    inj = FaultInjector(parse_faults("dup=0.05,seed=4"))
    n = 20_000
    out = b"".join(inj.feed(bytes([i % 256]) * 3, 0.0) for i in range(n))
    dups = (len(out) - 3 * n) // 3
    assert dups == inj.stats.chunks_duplicated
    assert _within(dups, n, 0.05)


# -- replay --------------------------------------------------------------------------------


def test_same_seed_same_output_other_seed_other_output() -> None:
    data = _noise(200_000)
    text = "corrupt=0.01,drop=0.001,burst=0.001:20,dup=0.01,seed=7"
    runs = [FaultInjector(parse_faults(text)).feed(data, 0.0) for _ in range(2)]
    assert runs[0] == runs[1]
    other = FaultInjector(parse_faults(text.replace("seed=7", "seed=8"))).feed(data, 0.0)
    assert other != runs[0]
    assert FaultInjector(parse_faults(text), stream=1).feed(data, 0.0) != runs[0]


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(1, 5000), min_size=1, max_size=30))
def test_byte_faults_do_not_depend_on_chunking(cuts: list[int]) -> None:
    data = _noise(sum(cuts), seed=len(cuts))
    spec = parse_faults("corrupt=0.02,drop=0.01,burst=0.002:30,seed=5")
    whole = FaultInjector(spec).feed(data, 0.0)
    inj, pos, parts = FaultInjector(spec), 0, []
    for n in cuts:
        parts.append(inj.feed(data[pos : pos + n], 0.0))
        pos += n
    assert b"".join(parts) == whole


# -- frame mode ----------------------------------------------------------------------------


def _frames(n: int, signed_every: int = 0) -> list[bytes]:
    """Real MAVLink 2 frames of several lengths, some signed, packed by pymavlink."""
    rnd = random.Random(n)
    plain = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    signer = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    signer.signing.secret_key = bytes(range(32))
    signer.signing.link_id = 1
    signer.signing.sign_outgoing = True
    signer.signing.timestamp = 1
    out = []
    for i in range(n):
        mav = signer if signed_every and i % signed_every == 0 else plain
        kind = i % 3
        if kind == 0:
            msg = mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
        elif kind == 1:
            msg = mav.param_value_encode(b"CTRL_LAMBDA", rnd.random(), 9, 30, i % 30)
        else:
            msg = mav.log_data_encode(1, 90 * i, 90, rnd.randbytes(90))
        out.append(bytes(msg.pack(mav)))
    return out


def test_frame_drop_loses_exactly_whole_frames() -> None:
    frames = _frames(20_000, signed_every=7)
    assert any(f[2] & 1 for f in frames) and len({len(f) for f in frames}) >= 4
    inj = FaultInjector(parse_faults("frame_drop=0.05,seed=11"))
    rnd = random.Random(3)
    stream, out = b"".join(frames), bytearray()
    pos = 0
    while pos < len(stream):  # fed in odd pieces: frames straddle feeds
        n = rnd.randint(1, 700)
        out += inj.feed(stream[pos : pos + n], 0.0)
        pos += n
    out += inj.end(0.0)
    # the output is the input with whole frames taken out
    kept, i = [], 0
    for frame in frames:
        if out[i : i + len(frame)] == frame:
            kept.append(frame)
            i += len(frame)
    assert i == len(out)
    dropped = len(frames) - len(kept)
    assert dropped == inj.stats.frames_dropped and inj.stats.frames_seen == len(frames)
    assert _within(dropped, len(frames), 0.05)
    parser = mavlink2.MAVLink(None)
    assert len(parser.parse_buffer(bytes(out)) or []) == len(kept)


def test_frame_mode_duplicates_whole_frames_and_passes_garbage() -> None:
    frames = _frames(3000)
    inj = FaultInjector(parse_faults("frames=1,dup=0.1,seed=2"))
    out = inj.feed(b"\x00\x01garbage" + b"".join(frames), 0.0) + inj.end(0.0)
    assert out.startswith(b"\x00\x01garbage")
    parser = mavlink2.MAVLink(None)
    got = parser.parse_buffer(out[9:]) or []
    assert len(got) == len(frames) + inj.stats.chunks_duplicated
    assert _within(inj.stats.chunks_duplicated, len(frames), 0.1)


# -- delay, jitter, disconnect (sans-I/O) --------------------------------------------------


def test_delay_and_jitter_hold_bytes_until_due() -> None:
    inj = FaultInjector(parse_faults("delay_ms=20,jitter_ms=5,seed=1"))
    assert inj.feed(b"hello", 1.000) == b""
    assert inj.poll(1.0149) == b""
    assert 1.015 <= (inj.next_due_s or 0) <= 1.025
    assert inj.poll(1.0251) == b"hello"
    assert inj.next_due_s is None


def test_jitter_keeps_byte_order() -> None:
    inj = FaultInjector(parse_faults("delay_ms=10,jitter_ms=10,seed=2"))
    out = bytearray()
    for i in range(1000):
        out += inj.feed(bytes([i % 256]), i * 0.001)
    out += inj.poll(10.0)
    assert bytes(out) == bytes(i % 256 for i in range(1000))


def test_injector_disconnect_after_bytes_and_at_time() -> None:
    inj = FaultInjector(parse_faults("disconnect_after=100"))
    assert inj.feed(b"a" * 60, 0.0) == b"a" * 60 and not inj.disconnected
    assert inj.feed(b"b" * 60, 0.1) == b"b" * 40 and inj.disconnected
    assert inj.feed(b"c" * 10, 0.2) == b""
    assert inj.stats.bytes_cut == 30

    inj = FaultInjector(parse_faults("disconnect_at_s=1,delay_ms=500"))
    assert inj.feed(b"early", 10.0) == b""
    assert inj.feed(b"in flight", 10.8) == b"early"
    assert inj.feed(b"late", 11.0) == b"" and inj.disconnected
    assert inj.poll(20.0) == b""  # what was on the wire went with the cable


# -- the pyserial wrapper over a real loop:// port ---------------------------------------


def _loop(spec: str, timeout: float | None = 1.0) -> FaultySerial:
    return FaultySerial(serial.serial_for_url("loop://", timeout=timeout), parse_faults(spec))


def test_wrapper_over_loop_clean_and_in_waiting() -> None:
    port = _loop("delay_ms=0")
    data = _noise(3000)
    assert port.write(data) == len(data)
    deadline = time.monotonic() + 2
    while port.in_waiting < len(data) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert port.in_waiting == len(data)
    assert port.read(len(data)) == data
    port.close()
    assert not port.is_open
    with pytest.raises(serial.PortNotOpenError):
        port.read(1)


def test_wrapper_applies_faults_both_ways_with_own_seeds() -> None:
    spec = parse_faults("corrupt=0.05,drop=0.01,seed=9")
    port = FaultySerial(serial.serial_for_url("loop://", timeout=0.3), spec)
    data = _noise(3000, seed=1)
    port.write(data)
    got = port.read(len(data))
    # tx stream 2 then rx stream 1; byte faults do not depend on chunking
    tx, rx = FaultInjector(spec, stream=2), FaultInjector(spec, stream=1)
    assert got == rx.feed(tx.feed(data, 0.0), 0.0)
    assert port.tx_stats.bytes_corrupted > 0 and port.rx_stats.bytes_corrupted > 0
    port.close()


def test_wrapper_timeout_and_delay() -> None:
    port = _loop("delay_ms=80", timeout=0.05)
    t0 = time.monotonic()
    assert port.read(1) == b""
    assert 0.04 <= time.monotonic() - t0 < 2.0  # upper bounds generous for a loaded CI
    port.timeout = 1.0
    port.write(b"ping")
    t0 = time.monotonic()
    assert port.read(4) == b"ping"
    assert 0.07 <= time.monotonic() - t0 < 2.5  # 80 ms out (tx), 80 ms back in (rx)
    port.close()


def test_wrapper_disconnect_after_n_bytes_raises_serial_exception() -> None:
    port = _loop("disconnect_after=100")
    port.write(b"x" * 50)  # 50 bytes out
    assert port.read(50) == b"x" * 50  # 50 back in: 100, the link dies
    with pytest.raises(serial.SerialException):
        port.write(b"y")
    with pytest.raises(LinkDisconnected, match="disconnect_after=100"):
        port.read(1)
    port.close()


def test_wrapper_disconnect_at_time() -> None:
    now = [0.0]
    port = FaultySerial(
        serial.serial_for_url("loop://", timeout=0.05),
        parse_faults("disconnect_at_s=2"),
        clock=lambda: now[0],
    )
    port.write(b"ok")
    assert port.read(2) == b"ok"
    now[0] = 2.5
    with pytest.raises(serial.SerialException, match="disconnect_at_s=2"):
        port.read(1)
    port.close()


def test_open_port_by_url() -> None:
    assert split_faults_url("sim://?seed=1&faults=corrupt=0.1,seed=2&x=y") == (
        "sim://?seed=1&x=y",
        "corrupt=0.1,seed=2",
    )
    assert split_faults_url("loop://") == ("loop://", None)
    port = open_port("loop://?faults=corrupt=1,seed=1", timeout=0.5)
    assert isinstance(port, FaultySerial)
    port.write(b"\x00" * 10)
    got = port.read(10)  # one bit flipped going out, one coming back (maybe the same one)
    assert len(got) == 10 and any(got)
    assert all(bin(b).count("1") in (0, 2) for b in got)
    port.close()
    plain = open_port("loop://", timeout=0.1)
    assert not isinstance(plain, FaultySerial)
    plain.close()
    with pytest.raises(FaultSpecError, match="faults"):
        open_port("loop://?faults=drop=0.1", faults="drop=0.2")
    with pytest.raises(UsageError, match="drop"):
        open_port("loop://?faults=drop=7")


def test_wire_faults_on_a_session_pair_param_fetch() -> None:
    """The SessionPair hook: a full parameter fetch through 1 % corruption, 5 % frame loss."""
    ops = pytest.importorskip("ada_ground.link.ops")
    from ada_ground.link.responder import Responder
    from ada_ground.link.session import Session
    from ada_ground.sim.agent import SimAgent
    from ada_ground.testing.pair import SessionPair
    from firmware_protocol.params import PARAMS

    wire = WireFaults("corrupt=0.01,frame_drop=0.05,seed=4")
    agent = SimAgent(None, seed=1)
    pair = SessionPair(Session(), Responder(agent, build="paper", uid=7), wire)
    op = pair.run_op(ops.ParamFetch(pair.ground), max_s=60.0)
    assert op.done, op.error
    assert list(op.result()) == [p.name for p in PARAMS]
    assert wire.down.stats.frames_seen > 0 and wire.down.stats.bytes_corrupted > 0
    assert op.result() == {k: pytest.approx(v, rel=1e-6) for k, v in agent.params.items()}
