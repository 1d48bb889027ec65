"""The simulated published ADA: the simulator's dive on the wire, as the published sketch prints."""

from __future__ import annotations

import copy
import os
import time

import numpy as np
import pytest
import serial

import ada_ground.ports  # noqa: F401  (registers sim://)
from ada_ground.control.hardware import STEP_DEG, SURFACE_COUNT
from ada_ground.errors import UsageError
from ada_ground.link.session import Session
from ada_ground.ports.endpoints import SimOptions, make_endpoint
from ada_ground.ports.protocol_sim import parse_url
from ada_ground.ports.published import (
    NOISE_CHARS,
    LineNoise,
    PublishedEndpoint,
    make_published,
)
from ada_ground.ports.runner import USB_BYTES_S, AgentRunner
from ada_ground.ports.serve import USB_STALL_S, Server
from ada_ground.sim.published import Phase, PublishedSketch
from ada_ground.station.link import open_port
from firmware_protocol import ramlog, textdump
from firmware_protocol.builds import PUBLISHED_BUILD
from firmware_protocol.params import complete

_RUNS: dict[int, tuple[bytes, PublishedSketch]] = {}


def dived(seed: int = 2, noise: LineNoise | None = None) -> tuple[bytes, PublishedEndpoint]:
    """(everything it printed until its dump began, an endpoint about to print its first
    dump byte): the dive is simulated once per seed, each call gets its own copy."""
    if seed not in _RUNS:
        ep = make_published(seed=seed)
        out = bytearray()
        while ep.sketch.phase != Phase.DUMPING:
            ep.step()
            out += ep.data_to_send()
        _RUNS[seed] = (bytes(out), ep.sketch)
    before, sketch = _RUNS[seed]
    return before, PublishedEndpoint(copy.deepcopy(sketch), noise)


def test_its_wire_is_the_sketch_s_text_from_the_simulator_s_dive() -> None:
    before, ep = dived()
    lines = before.split(b"\r\n")
    assert lines[-1] == b""  # println lines only, CRLF
    dummies = lines.count(textdump.DUMMY.encode())
    ups = lines.count(textdump.UP.encode())
    assert dummies + ups == len(lines) - 1  # nothing else before the dump
    assert dummies == ramlog.FIRMWARE_RECORDS  # one 'dummy' per 25 ms loop of the 64 s dive
    z, gamma = ep.ram()
    # one 'up' per motor step from where the dive left the gear to count 9000
    assert ups == SURFACE_COUNT - round((gamma[-1] + 57.5) / STEP_DEG)
    # the RAM log is the simulator's own: what the agent logged (its 40 Hz image, float32)
    image = ramlog.decode(ep.sketch.agent.logs()[2])
    assert np.array_equal(image.samples[:, 0], z) and np.array_equal(image.samples[:, 1], gamma)
    assert ep.params == complete(PUBLISHED_BUILD) and ep.logs() == {}
    # then the blocks, forever and identical, exactly as textdump renders the RAM
    block = textdump.encode(z, gamma)
    dump = b"".join(ep.data_to_send(7000) for _ in range(30))
    assert dump == (block * 5)[:len(dump)] and len(dump) == 30 * 7000
    # no byte of it is MAVLink
    ground = Session()
    ground.receive_data(before + dump)
    assert ground.stats.frames_received == 0 and ground.heartbeats == 0


def test_silent_until_pressed_deep_enough() -> None:
    ep = make_published(seed=1, press_at_s=None)
    for _ in range(400):
        ep.step()
        assert ep.data_to_send() == b""
    assert ep.sketch.phase == Phase.WAITING
    ep.sketch.press()
    first = None
    for k in range(400):
        ep.step()
        if ep.data_to_send() and first is None:
            first = k
    # homing (end switch, 4900 steps back at 2500 steps/s) and the 1 s wait come first
    assert first is not None and 120 <= first <= 260
    shallow = make_published(seed=1, press_depth_m=0.1)  # 1023 mbar < the sketch's 1050
    for _ in range(600):
        shallow.step()
        assert shallow.data_to_send() == b""


def test_line_noise_is_seeded_placed_and_the_same_for_any_reads() -> None:
    block = dived()[1].sketch.block

    def dump_of(noise: LineNoise, chunk: int, n: int = 4 * len(block)) -> bytes:
        ep = dived(noise=noise)[1]
        out = bytearray()
        while len(out) < n:
            out += ep.data_to_send(chunk)
        return bytes(out[:n])

    noise = LineNoise(join_bytes=30_000, char_error_rate=1e-3, seed=9)
    a, b = dump_of(noise, 300), dump_of(noise, 4096)
    assert a == b
    clean = (block * 5)[30_000:30_000 + len(a)]
    diff = _differ(a, clean)
    expected = 1e-3 * len(a)
    assert abs(len(diff) - expected) < 5 * expected ** 0.5
    assert all(a[i] in NOISE_CHARS for i in diff)
    one = dump_of(LineNoise(corrupt_at={len(block) + 5: ord("x")}), 1000)
    assert _differ(one, block * 5).tolist() == [len(block) + 5]


def _differ(a: bytes, b: bytes) -> np.ndarray:
    n = min(len(a), len(b))
    return np.flatnonzero(np.frombuffer(a[:n], np.uint8) != np.frombuffer(b[:n], np.uint8))


def test_sim_url_options_for_the_published_build() -> None:
    opts, _, baud = parse_url("sim://?build=published&seed=3&press=never&join=100&noise=1e-4")
    assert (opts.build, opts.press_s, opts.join_bytes, opts.noise, baud) == (
        "published", None, 100, 1e-4, 0)  # USB serial: as fast as read
    assert parse_url("sim://?build=published&baud=9600")[2] == 9600
    with pytest.raises(serial.SerialException, match="join is an option of build=published"):
        parse_url("sim://?join=5")
    for bad, message in (({"build": "nope"}, "build: 'nope' is not known"),
                         ({"build": "published", "plan": "hold"}, "plan: not for build"),
                         ({"build": "published", "noise": 2.0}, "noise: 2.0 is not a prob")):
        with pytest.raises(UsageError, match=message):
            make_endpoint(SimOptions(**bad))


def test_usb_serial_is_as_fast_as_read_and_loses_nothing() -> None:
    port = serial.serial_for_url("sim://?build=published&speed=200&seed=2&join=0", timeout=0.05)
    try:
        got = bytearray()
        deadline = time.monotonic() + 30
        while not got and time.monotonic() < deadline:  # the dive first (0.35 s at x200)
            got += port.read(4096)
        time.sleep(0.3)  # a reader that stalls: the sketch waits, nothing is dropped
        t0 = time.monotonic()
        while len(got) < 600_000:
            got += port.read(max(port.in_waiting, 1))
        rate = (len(got) - 64 * 1024) / (time.monotonic() - t0)
    finally:
        port.close()
    block = dived()[1].sketch.block
    assert bytes(got) == (block * (len(got) // len(block) + 1))[:len(got)]
    assert 0.5 * USB_BYTES_S < rate < 1.1 * USB_BYTES_S  # USB 1.1 full speed, bulk


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")
def test_served_pty_waits_for_a_slow_reader_and_drops_for_none() -> None:
    _, ep = dived()
    block = ep.sketch.block
    server = Server(AgentRunner(ep, speed=40, baud=0), pty=True).start()
    try:
        time.sleep(3 * USB_STALL_S)  # nobody reads: the sketch's USB serial gives up on us
        port = open_port(server.pty_path)
        got = bytearray()
        try:
            for _ in range(25):  # a slow reader: 4 kB every 40 ms (100 kB/s)
                got += port.read(4096)
                time.sleep(0.04)
        finally:
            port.close()
    finally:
        server.stop()
    sent = ep.sketch.dump_bytes_read
    assert sent > 2 * len(block) + len(got)  # more was printed than read: dropped unread
    start = (block * 3).find(bytes(got[:2000]))
    assert 0 <= start and bytes(got) == (block * 5)[start:start + len(got)]  # no gap
