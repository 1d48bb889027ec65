"""The live view: it starts live on a pty that has buffered seconds of telemetry, draws
sparklines and a depth strip, streams the dive layout into Rerun, and finds the viewer of
the environment (a missing one is one line and exit 2)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ada_ground.cli._viewer import ENV, candidates
from ada_ground.ports.endpoints import SimOptions, make_endpoint
from ada_ground.ports.runner import AgentRunner
from ada_ground.ports.serve import Server
from ada_ground.station.link import Link
from ada_ground.station.live import (
    BLOCKS,
    History,
    RerunSink,
    depth_strip,
    live_blueprint,
    render,
    skip_backlog,
    sparkline,
)
from tests._ground import cli
from tests._rrd import read

ADA = str(Path(sys.executable).with_name("ada-ground"))
BARE_ENV = {k: v for k, v in os.environ.items()
            if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET", ENV, "VIRTUAL_ENV")}
BARE_ENV["PATH"] = "/usr/bin:/bin"  # the venv is not activated


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")
def test_connect_over_a_pty_starts_live_not_with_the_buffered_seconds(capsys, tmp_path):
    runner = AgentRunner(make_endpoint(SimOptions(seed=4)), speed=1, baud=115200)
    server = Server(runner, pty=True).start()
    try:
        time.sleep(4.0)  # nobody reads: ~4 s of telemetry wait in the pty and the server
        opened = time.time()
        tlog = tmp_path / "live.tlog"
        code, out, err = cli(capsys, "connect", server.pty_path, "--duration", "2",
                             "--record", str(tlog))
    finally:
        server.stop()
    assert code == 0, err
    from pymavlink import mavutil  # an independent reader of MAVProxy's tlog format

    reader = mavutil.mavlink_connection(str(tlog))
    pos = []
    while (msg := reader.recv_match(type="GLOBAL_POSITION_INT")) is not None:
        pos.append((msg.time_boot_ms / 1000.0, msg._timestamp))
    assert len(pos) >= 10
    first_agent_s, first_wall = pos[0]
    assert first_agent_s > 3.0, pos[:3]  # not the telemetry of second 0..3
    assert first_wall >= opened - 0.1
    agent_span = pos[-1][0] - pos[0][0]
    wall_span = pos[-1][1] - pos[0][1]
    assert abs(agent_span - wall_span) < 0.6  # recorded as it came: one wall time per set
    assert "depth █" in out and any(b in out for b in BLOCKS)


def _first_telemetry_s(link: Link) -> float:
    from ada_ground.link.events import TelemetryReceived

    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        for ev in link.pump():
            if isinstance(ev, TelemetryReceived) and "t_s" in link.session.telemetry:
                return link.session.telemetry["t_s"]
    raise AssertionError("no telemetry")


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")
def test_skip_backlog_reads_past_what_the_pty_buffered_while_nobody_read():
    """A slow start (the old `connect --rerun` waited here for the viewer to come up) lets
    seconds of telemetry pile up in the pty; skip_backlog reads past them."""
    runner = AgentRunner(make_endpoint(SimOptions(seed=6)), speed=1, baud=115200)
    server = Server(runner, pty=True).start()
    booted = time.monotonic()
    try:
        with Link.open(server.pty_path) as link:
            link.connect()
            time.sleep(4.0)  # nobody reads
            assert link.port.in_waiting > 1000
            behind = (time.monotonic() - booted) - _first_telemetry_s(link)
            assert behind > 1.0  # without skipping, the view would show old values
            link.wait(0.3)
            time.sleep(4.0)
            skipped = skip_backlog(link)
            behind = (time.monotonic() - booted) - _first_telemetry_s(link)
            assert skipped > 2000 and behind < 0.6
    finally:
        server.stop()


def test_skip_backlog_returns_quickly_on_a_live_stream():
    with Link.open("sim://?speed=1&baud=0") as link:
        link.connect()
        t0 = time.monotonic()
        skip_backlog(link)
        assert time.monotonic() - t0 < 1.0


def test_sparkline_and_strip_show_what_the_history_holds():
    assert sparkline([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]) == BLOCKS
    assert sparkline([None, 2.0, None, 5.0]) == BLOCKS[0] * 2 + BLOCKS[7]
    h = History(window_s=10.0)
    for i in range(101):  # 10 s: dive from the surface to 0.3 m, setpoint 0.25 m
        h.add({"t_s": i / 10, "z_m": 0.03 * i / 10, "z_d_m": 0.25})
    lines = depth_strip(h, width=20, rows=5).plain.splitlines()
    assert lines[0].startswith(" 0.00 m") and lines[4].startswith(" 0.30 m")
    assert lines[0][8] == "█" and lines[4].rstrip().endswith("█")  # surface top, deeper down
    assert "─" in lines[3]  # 0.25 m is on the fourth row of 0 .. 0.3
    rest = History(window_s=10.0)  # at the surface: sub-millimetre noise is no dive
    for i in range(101):
        rest.add({"t_s": i / 10, "z_m": 2e-4 * (-1) ** i, "z_d_m": 0.0})
    still = depth_strip(rest, width=20, rows=7).plain.splitlines()
    assert [ln[:7] for ln in still[:7]] == [f"{0.01 * r:5.2f} m" for r in range(7)]
    assert "█" not in "".join(still[1:7])  # all of it on the top row
    h.add({"t_s": 0.5, "z_m": 0.0})  # the agent rebooted: the history starts again
    assert h.series("z_m") == [0.0]


def test_live_layout_and_signals_stream_into_rerun(tmp_path):
    import rerun as rr

    path = tmp_path / "live.rrd"
    rec = rr.RecordingStream("ada_ground_live_test")
    rec.save(str(path), default_blueprint=live_blueprint())
    with Link.open("sim://?speed=10&baud=0") as link:
        link.connect()
        sink = RerunSink(rec, link.session, "t 1", "AFFL")
        link.listeners.append(sink)
        link.wait(2.5)
    rec.flush()
    rec.disconnect()
    rrd = read(path)
    names = {v.name: v for v in rrd.views}
    for name in ("depth z and setpoint z_d [m] (positive down)", "tracking error z - z_d [m]",
                 "membrane angle gamma [deg]", "sliding variable sigma [m/s^2] (eq. 7)",
                 "d_hat [N/s] (eq. 6)", "link: received [B/s]"):
        assert names[name].cls == "TimeSeries", name
    assert names["depth z and setpoint z_d [m] (positive down)"].origin == "/live/depth"
    assert rrd.panels["blueprint_panel"] == 2 and rrd.panels["time_panel"] == 2
    z = "/live/depth/AFFL/t_1/z_m"
    assert sink.paths["z_m"] == z and sink.paths["z_d_m"] == "/live/depth/AFFL/t_1/z_d_m"
    assert rrd.rows[z] >= 10 * 2  # 10 Hz telemetry of agent time, sped up
    assert rrd.components[z]["SeriesLines:names"][0] == ["depth z [m]"]
    assert rrd.rows["/live/link_rate/AFFL/t_1"] >= 1
    assert rrd.rows["/live/error/AFFL/t_1"] == rrd.rows[z]


def test_the_viewer_of_the_venv_is_found_without_activating_it():
    found = candidates(path_env="")  # nothing on PATH
    assert found, "rerun-sdk ships its viewer in the rerun_cli package"
    done = subprocess.run([str(found[0]), "--version"], capture_output=True, text=True,
                          timeout=30, env=BARE_ENV)
    assert done.returncode == 0 and "rerun" in done.stdout.lower()


def test_a_missing_viewer_is_one_line_and_exit_2():
    env = {**BARE_ENV, ENV: "/nonexistent/rerun"}
    done = subprocess.run([ADA, "connect", "sim://", "--rerun"], capture_output=True,
                          text=True, timeout=60, env=env)
    assert done.returncode == 2
    assert done.stderr == "ada-ground: ADA_RERUN_VIEWER=/nonexistent/rerun: no such viewer " \
                          "executable\n"


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


@pytest.mark.skipif(_listening(9876), reason="a Rerun viewer already runs on 9876")
def test_a_viewer_that_cannot_open_a_window_is_one_line_and_exit_2():
    done = subprocess.run([ADA, "connect", "sim://", "--rerun"], capture_output=True,
                          text=True, timeout=60, env=BARE_ENV)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr
    assert "rerun_cli" in lines[0] and "could not start" in lines[0]  # found, not on PATH


def test_the_view_says_what_the_agent_does_in_its_state():
    """'surfaced' is the membrane fully out, not ADA at the surface: the view says so."""
    from rich.console import Console

    from firmware_protocol.dive import MEANING, DiveState

    assert set(MEANING) == set(DiveState)
    with Link.open("sim://?speed=1&baud=0") as link:
        link.connect()
        console = Console(width=120, record=True)
        console.print(render(link.session, "sim://", time.monotonic()))
    text = console.export_text()
    assert "dive state" in text and MEANING[DiveState.IDLE] in text
