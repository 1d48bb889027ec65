"""What a new user sees (issue 14, items 4, 8, 9, 12), driven through the real CLI: one line
and exit 2 for each mistake, help that reads right, messages that say what happened."""

from __future__ import annotations

import pytest

from ada_ground.errors import AdaGroundError
from ada_ground.station.link import pyserial_url
from firmware_protocol.params import PARAMS
from tests._cli import one_line, run_cli
from tests._ground import served_dived_agent

SIM = "sim://?speed=40&baud=0&seed=1"


@pytest.fixture
def cli(capsys, monkeypatch):
    def run(*argv: str) -> tuple[int, str, str]:
        return run_cli(list(argv), capsys, monkeypatch)
    return run


# --- item 4: download-logs --out <a file> ---------------------------------------------------
def test_download_into_an_existing_file_is_refused_before_the_port_is_opened(cli, tmp_path):
    note = tmp_path / "notes.txt"
    note.write_text("mine\n")
    code, _, err = cli("download-logs", "/dev/ttyNOPE", "--out", str(note))
    assert code == 2  # the port (which does not exist) was never opened: the --out line
    assert one_line(err) == (f"ada-ground: {note}: is a file, not a folder: --out names the log "
                             "folder to create (choose another name)")
    assert note.read_text() == "mine\n"


# --- item 8: plan values of the wrong type -----------------------------------------------
@pytest.mark.parametrize(("value", "said"), [
    ("true", "profile.period_s: true is not a number (allowed 1 .. 3600 s)"),
    ('"30"', "profile.period_s: '30' is text, not a number (allowed 1 .. 3600 s; write it "
             "without quotes)"),
])
@pytest.mark.parametrize("command", ["sim-run", "dive-upload"])
def test_plan_values_of_the_wrong_type_are_refused_like_ranges(cli, tmp_path, value, said,
                                                               command):
    plan = tmp_path / "p.toml"
    plan.write_text(f'name = "p"\n[profile]\nkind = "sine"\nperiod_s = {value}\n')
    argv = (["sim", "run", "--plan", str(plan), "--out", str(tmp_path / "o")]
            if command == "sim-run" else ["dive", "upload", str(plan), "--port", "/dev/ttyNOPE"])
    code, _, err = cli(*argv)
    assert code == 2 and one_line(err) == f"ada-ground: {plan}: {said}"
    assert not (tmp_path / "o").exists()


def test_a_gains_value_of_the_wrong_type_too(cli, tmp_path):
    plan = tmp_path / "g.toml"
    plan.write_text('[gains]\nCTRL_LAMBDA = "0.9"\n')
    code, _, err = cli("sim", "run", "--plan", str(plan), "--out", str(tmp_path / "o"))
    assert code == 2 and "gains.CTRL_LAMBDA: '0.9' is text, not a number" in one_line(err)


# --- item 9: ports as MAVProxy users type them ---------------------------------------------
def test_mavproxy_port_forms_become_pyserial_urls():
    assert pyserial_url("tcp:127.0.0.1:5760") == ("socket://127.0.0.1:5760", None)
    assert pyserial_url("tcpout:host:5760?faults=drop=0.1") == ("socket://host:5760?faults=drop"
                                                                "=0.1", None)
    assert pyserial_url("/dev/ttyACM0,57600") == ("/dev/ttyACM0", 57600)
    assert pyserial_url("COM3,9600") == ("COM3", 9600)
    assert pyserial_url("sim://?speed=20") == ("sim://?speed=20", None)
    for bad in ("udp:127.0.0.1:14550", "udpin:0.0.0.0:14550", "udpout:10.0.0.1:14550",
                "tcpin:0.0.0.0:5760", "tcp:localhost:abc", "socket://localhost:abc"):
        with pytest.raises(AdaGroundError):
            pyserial_url(bad)


@pytest.mark.parametrize(("port", "said"), [
    ("udp:127.0.0.1:14550", "udp:127.0.0.1:14550: UDP links and listening TCP ports are not "
                            "something ada-ground opens"),
    ("tcp:localhost:abc", "tcp:localhost:abc: expected tcp:HOST:PORT with a port number"),
    ("socket://localhost:abc", "expected socket://HOST:PORT with a port number"),
])
def test_a_port_ada_ground_cannot_open_is_one_line_with_the_form_to_use(cli, port, said):
    code, _, err = cli("dive", "status", "--port", port)
    line = one_line(err)
    assert code == 2 and said in line
    if port.startswith("udp"):
        assert "use tcp:HOST:PORT or socket://HOST:PORT" in line


def test_tcp_form_reaches_a_served_agent(cli):
    with served_dived_agent(seed=5, baud=0, dive_s=2.0, timeout_s=30.0) as (url, _):
        code, out, err = cli("dive", "status", "--port", url.replace("socket://", "tcp:"))
    assert code == 0 and out.startswith("state     surfaced"), err


def test_sim_serve_tcp_text_that_is_no_port(cli):
    code, _, err = cli("sim", "serve", "--tcp", "localhost:abc")
    assert code == 2 and one_line(err) == ("ada-ground: --tcp: 'abc' is not a port number "
                                           "(HOST:PORT or PORT, e.g. 127.0.0.1:5760)")


# --- item 12: help and messages ------------------------------------------------------------
def _commands() -> list[list[str]]:
    import typer

    from ada_ground.cli.main import app

    root = typer.main.get_command(app)
    out = []
    for name, cmd in root.commands.items():  # type: ignore[attr-defined]
        subs = getattr(cmd, "commands", None)
        out += [[name, sub] for sub in subs] if subs else [[name]]
    return out


def test_help_shows_flags_without_a_type_and_says_the_defaults(cli):
    helps = {}
    for argv in _commands():
        code, out, err = cli(*argv, "--help")
        assert code == 0, err
        assert "<bool>" not in out, argv
        helps[" ".join(argv)] = " ".join(out.split())
    assert "--rerun also stream" in helps["connect"]
    assert "--pty open a pseudo-terminal (alone: no TCP; with --tcp: both)" in helps["sim serve"]
    assert "[default: one per address, ~/.local/state/ada-ground/sim-flash/tcp-HOST-PORT.json" \
        in helps["sim serve"].replace("ada- ground", "ada-ground")
    for opt in ("--trials <int range> number of dives [default: the plan's]",
                "--seed <int range> random seed [default: the plan's]"):
        assert opt in helps["sim run"]
    assert "--overwrite replace an earlier demo" in helps["demo"]
    assert "--force analyse EEPROM v1 images" in helps["analyse report"]


def test_params_set_of_a_misspelt_name_offers_the_right_one_and_the_list(cli):
    code, _, err = cli("params", "set", "ctrl_lamda", "0.9", "--port", SIM)
    assert code == 2 and one_line(err) == (
        "ada-ground: parameter CTRL_LAMDA: unknown parameter; did you mean CTRL_LAMBDA? "
        "(`ada-ground params list` shows all " + str(len(PARAMS)) + ")")
    plan_err = _plan_error_for({"gains": {"CTRL_LAMDA": 0.9}})
    assert plan_err == ("plan: gains.CTRL_LAMDA: unknown parameter; did you mean CTRL_LAMBDA? "
                        "(`ada-ground params list` shows all " + str(len(PARAMS)) + ")")


def _plan_error_for(doc: dict) -> str:
    from ada_ground.sim.plan import PlanError, parse_plan

    with pytest.raises(PlanError) as info:
        parse_plan(doc)
    return str(info.value)


def test_params_list_without_a_port_shows_the_table(cli):
    code, out, err = cli("params", "list")
    assert code == 0 and "CTRL_LAMBDA" in out and "0.05 .. 5 1/s" in out
    assert "the table's defaults: pass --port PORT or set ADA_PORT" in err


def test_timeout_0_is_refused_and_a_short_one_is_blamed_not_the_baud_rate(cli):
    code, _, err = cli("dive", "status", "--port", SIM, "--timeout", "0")
    assert code == 2 and one_line(err) == (
        "ada-ground: --timeout: must be more than 0 s, not 0 (seconds to wait for the agent's "
        "HEARTBEAT, which comes once a second)")


def test_dive_start_says_what_the_agent_does_and_counts_are_singular(cli, tmp_path):
    from ada_ground.ports.endpoints import SimOptions, make_endpoint
    from ada_ground.ports.runner import AgentRunner
    from ada_ground.ports.serve import Server

    plan = tmp_path / "one.toml"
    plan.write_text('[gains]\nCTRL_LAMBDA = 0.9\n')
    runner = AgentRunner(make_endpoint(SimOptions(seed=2)), speed=4, baud=0)
    server = Server(runner, tcp=("127.0.0.1", 0)).start()
    try:
        url = "tcp:{}:{}".format(*server.tcp_address)
        code, out, err = cli("dive", "upload", str(plan), "--port", url)
        assert code == 0, err
        assert out.splitlines()[-1].startswith(f"plan {plan}: 1 parameter changed, ")
        code, out, err = cli("dive", "start", "--port", url)
        assert code == 0, err
        assert out.strip() in (
            "dive started: the agent is armed and homing its membrane, it dives in a few "
            "seconds (`ada-ground dive status` shows the state)",
            "dive started: the agent is diving")
    finally:
        server.stop()
