"""The ground-station CLI: the user's journey on a served simulated agent, and the
errors a user meets (one line, exit code 2, no traceback)."""

from __future__ import annotations

import errno
import os
import threading
import time

import pytest
import serial

from ada_ground.ports.endpoints import SimOptions, make_endpoint
from ada_ground.ports.runner import AgentRunner
from ada_ground.ports.serve import Server
from ada_ground.station import dive as dive_ops
from ada_ground.station.link import Link, _port_error
from firmware_protocol.dive import DiveState
from tests._ground import cli, held


@pytest.fixture()
def served(firmware):
    runner = AgentRunner(make_endpoint(SimOptions(seed=5, firmware=firmware)), speed=40, baud=0)
    server = Server(runner, tcp=("127.0.0.1", 0)).start()
    host, port = server.tcp_address
    yield server, f"socket://{host}:{port}"
    server.stop()


def test_the_journey_params_plan_dive_watch_download(served, capsys, tmp_path):
    server, url = served
    code, out, _ = cli(capsys, "params", "list", "--port", url)
    assert code == 0 and "CTRL_LAMBDA" in out and "0.05 .. 5 1/s" in out
    assert cli(capsys, "params", "set", "CTRL_LAMBDA", "1.2", "--port", url)[1:] \
        == ("CTRL_LAMBDA 1.2\n", "")
    parm = tmp_path / "ada.parm"
    assert cli(capsys, "params", "save", str(parm), "--port", url)[0] == 0
    parm.write_text(parm.read_text().replace("PROF_DEPTH       0.25", "PROF_DEPTH       0.3"))
    code, out, _ = cli(capsys, "params", "diff", str(parm), "--port", url)
    assert code == 0 and "PROF_DEPTH" in out and "1 of 28 parameters differ" in out
    code, out, _ = cli(capsys, "params", "load", str(parm), "--port", url)
    assert code == 0 and "PROF_DEPTH 0.25 -> 0.3" in out
    plan = tmp_path / "short.toml"
    plan.write_text('name = "short"\nduration_s = 4.0\n[profile]\nkind = "hold"\n'
                    'depth_m = 0.2\n[controller]\nkind = "affl"\n')
    code, out, _ = cli(capsys, "dive", "upload", str(plan), "--port", url)
    assert code == 0 and "read back equal" in out and "PROF_DEPTH 0.3 -> 0.2" in out
    code, out, err = cli(capsys, "dive", "start", "--wait", "15", "--port", url)
    assert code == 0 and "dive started" in out, err
    tlog = tmp_path / "live.tlog"
    code, out, _ = cli(capsys, "connect", url, "--duration", "1.5", "--record", str(tlog))
    assert code == 0 and "dive state" in out and tlog.stat().st_size > 100
    from pymavlink import mavutil  # an independent reader of MAVProxy's tlog format

    reader = mavutil.mavlink_connection(str(tlog))
    kinds = set()
    while (msg := reader.recv_match()) is not None:
        kinds.add(msg.get_type())
        assert abs(msg._timestamp - time.time()) < 60  # the 8-byte µs time stamps
    assert {"HEARTBEAT", "VFR_HUD", "NAMED_VALUE_FLOAT"} <= kinds
    with Link.open(url) as link:
        link.connect()
        dive_ops.wait_for_state(link, DiveState.SURFACED, 20.0)
    logs = held(server.runner.responder).logs()
    out_dir = tmp_path / "dive"
    code, out, err = cli(capsys, "download-logs", url, "--out", str(out_dir), "--erase")
    assert code == 0, err
    assert "erased on the agent" in out
    assert (out_dir / "eeprom.bin").read_bytes() == logs[1]
    assert (out_dir / "ram.bin").read_bytes() == logs[2]
    code, out, _ = cli(capsys, "dive", "status", "--port", url)
    assert code == 0 and "surfaced" in out


@pytest.mark.parametrize("args,message", [
    (["params", "set", "CTRL_LAMBDA", "9", "--port", "sim://"],
     "parameter CTRL_LAMBDA: 9.0 is out of range (allowed 0.05 .. 5 1/s)"),
    (["params", "get", "NOPE", "--port", "sim://"], "parameter NOPE: unknown parameter"),
    (["params", "list", "--port", "/dev/ttyDOES_NOT_EXIST"], "no such port"),
    (["params", "list", "--port", "sim://?speed=-1"], "speed must be > 0"),
    (["dive", "upload", "plans/does-not-exist.toml", "--port", "sim://"], "cannot read"),
])
def test_user_errors_are_one_line_and_exit_2(capsys, args, message):
    code, out, err = cli(capsys, *args)
    assert code == 2
    assert message in err and err.startswith("ada-ground: ") and err.count("\n") == 1
    assert "Traceback" not in err + out


def test_a_bad_plan_key_is_named(capsys, tmp_path):
    plan = tmp_path / "bad.toml"
    plan.write_text("[profile]\nkind = \"hold\"\ndepthm = 0.2\n")
    code, _, err = cli(capsys, "dive", "upload", str(plan), "--port", "sim://")
    assert code == 2 and "profile.depthm" in err


def _pty_talking(lines: bytes | None):
    """A pty whose other end prints ``lines`` over and over (None: stays silent)."""
    master, slave = os.openpty()
    import tty

    tty.setraw(slave)
    stop = threading.Event()

    def talk() -> None:
        while lines is not None and not stop.is_set():
            try:
                os.write(master, lines)
            except OSError:
                return
            time.sleep(0.05)

    threading.Thread(target=talk, daemon=True).start()
    return os.ttyname(slave), master, slave, stop


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")
@pytest.mark.parametrize("lines,message", [
    (b"0.123456, -1.234567\r\n0.124000, -1.230000\r\ndummy\r\n",
     "published firmware's serial text dump"),
    (None, "agent not answering"),
])
def test_nothing_speaking_mavlink_is_explained(capsys, lines, message):
    path, master, slave, stop = _pty_talking(lines)
    try:
        code, _, err = cli(capsys, "params", "list", "--port", path, "--timeout", "1.5")
    finally:
        stop.set()
        os.close(master)
        os.close(slave)
    assert code == 2 and message in err
    if lines is not None:
        assert "ada-ground analyse report" in err


def test_permission_denied_says_how_to_fix_it():
    exc = serial.SerialException(errno.EACCES, "could not open port /dev/ttyACM0: "
                                 "[Errno 13] Permission denied: '/dev/ttyACM0'")
    err = _port_error("/dev/ttyACM0", exc)
    assert "dialout" in str(err) and "permission denied" in str(err)


def test_sim_serve_binds_loopback_unless_told_otherwise():
    from ada_ground.ports.serve import parse_tcp

    assert parse_tcp("5760") == ("127.0.0.1", 5760)
    assert parse_tcp(":5760") == ("127.0.0.1", 5760)
    assert parse_tcp("0.0.0.0:5760") == ("0.0.0.0", 5760)
    runner = AgentRunner(make_endpoint(SimOptions()), speed=1, baud=0)
    server = Server(runner, tcp=parse_tcp("0"))
    try:
        assert server.tcp_address[0] == "127.0.0.1"
    finally:
        server.stop()
