"""The sim:// pyserial URL handler: found by serial_for_url, options, pacing, downloads."""

from __future__ import annotations

import time

import pytest
import serial

import ada_ground.ports  # noqa: F401  (registers the handler)
from ada_ground.ports.protocol_sim import parse_url
from ada_ground.station import download
from ada_ground.station.errors import LinkError
from ada_ground.station.link import Link
from firmware_protocol import mavlink as profile
from tests._ground import agent_of, dive_and_surface, fast_url


def test_serial_for_url_finds_the_handler_and_the_agent_speaks(firmware):
    assert "ada_ground.ports" in serial.protocol_handler_packages
    port = serial.serial_for_url(fast_url(firmware), timeout=0.05)
    try:
        data = b""
        end = time.monotonic() + 3
        while profile.AGENT_SYSID not in data[5:6] and time.monotonic() < end:
            data += port.read(256)
        assert data.startswith(bytes([0xFD])) and data[5] == profile.AGENT_SYSID
    finally:
        port.close()


def test_url_options_are_parsed_and_bad_ones_named():
    opts, speed, baud = parse_url("sim://?plan=plans/hold.toml&speed=20&seed=1"
                                  "&personality=paper&baud=115200")
    assert (opts.plan, opts.seed, opts.personality, speed, baud) == \
        ("plans/hold.toml", 1, "paper", 20.0, 115200)
    with pytest.raises(serial.SerialException, match="unknown option 'sped'"):
        parse_url("sim://?sped=2")
    with pytest.raises(serial.SerialException, match="speed must be > 0"):
        parse_url("sim://?speed=0")
    with pytest.raises(LinkError, match="unknown option"):
        Link.open("sim://?nope=1")
    assert parse_url("sim://?firmware=sitl")[0].firmware == "sitl"
    with pytest.raises(serial.SerialException, match="firmware must be one of python, sitl"):
        parse_url("sim://?firmware=teensy")


def test_bytes_are_paced_at_baud_over_ten(firmware):
    baud = 9600
    link = Link.open(fast_url(firmware, f"sim://?speed=1&baud={baud}"))
    try:
        link.connect()
        link.wait(1.0)  # the first agent loop may compile the kernels
        link.session.request_param_list()  # ~800 bytes of PARAM_VALUE at once
        t0, n0 = time.monotonic(), link.session.stats.bytes_received
        link.wait(1.0)
        rate = (link.session.stats.bytes_received - n0) / (time.monotonic() - t0)
        assert rate <= baud / 10 * 1.1 + 256  # plus the UART-sized burst allowance
        assert rate > baud / 10 * 0.8  # telemetry fills the line after the parameters
    finally:
        link.close()


def test_download_over_sim_url_is_byte_identical(tmp_path, firmware):
    with Link.open(fast_url(firmware)) as link:
        link.connect()
        dive_and_surface(link)
        result = download.download_logs(link, tmp_path / "dive")
        assert result.images == agent_of(link).logs()
        assert set(result.images) == {1, 2}
