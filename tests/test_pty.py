"""The ground station drives a simulated agent through a real pseudo-terminal.

`Server(pty=True)` opens the pty (os.openpty, raw mode) the way `sim serve --pty` does;
the station opens the slave path with pyserial like any /dev/ttyACM0.
"""

from __future__ import annotations

import os

import pytest
import serial

from ada_ground.ports.endpoints import SimOptions, make_endpoint
from ada_ground.ports.runner import AgentRunner
from ada_ground.ports.serve import Server
from ada_ground.station import dive, download, params
from ada_ground.station.errors import PortBusyError
from ada_ground.station.link import Link, open_port
from firmware_protocol.dive import DiveState

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")


@pytest.fixture()
def served():
    runner = AgentRunner(make_endpoint(SimOptions(seed=3)), speed=40, baud=115200)
    server = Server(runner, pty=True).start()
    yield server
    server.stop()


def test_params_dive_and_download_over_a_pty(served, tmp_path):
    assert served.pty_path is not None and served.pty_path.startswith("/dev/")
    with Link.open(served.pty_path) as link:
        assert isinstance(link.port, serial.Serial)  # the real POSIX serial backend
        link.connect(timeout_s=10)
        assert params.set_one(link, "DIVE_DURATION", 4.0) == 4.0
        assert params.fetch_all(link)["DIVE_DURATION"] == 4.0
        dive.start(link)
        dive.wait_for_state(link, DiveState.SURFACED, 20.0)
        result = download.download_logs(link, tmp_path / "pty-dive")
        assert result.images == served.runner.responder.agent.logs()
        assert link.session.stats.crc_errors == 0


def test_a_second_program_on_the_same_pty_is_told_it_is_busy(served):
    first = open_port(served.pty_path)
    try:
        with pytest.raises(PortBusyError, match="busy"):
            open_port(served.pty_path)
    finally:
        first.close()
