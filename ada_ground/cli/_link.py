"""Shared bits of the link commands: the PORT rule and opening a connected Link.

The PORT rule, the same for every command that talks to an agent: give it with
``--port/-p PORT`` or the environment variable ``ADA_PORT``; ``connect`` and
``download-logs`` also take it as their first argument (``ada-ground connect PORT``).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING

import typer

from ada_ground.errors import UsageError
from firmware_protocol.wire import DEFAULT_BAUD

if TYPE_CHECKING:
    from ada_ground.station.link import Link, Listener

PORT_HELP = ("serial port or URL: /dev/ttyACM0, COM3, /dev/ttyACM0,57600 (with its baud), "
             "tcp:127.0.0.1:5760 (as MAVProxy; socket:// too), sim://?speed=20")
PortOpt = typer.Option(None, "--port", "-p", envvar="ADA_PORT", help=PORT_HELP,
                       show_envvar=True)
PortArg = typer.Argument(help=PORT_HELP + " (or --port, or ADA_PORT)", show_default=False,
                         metavar="PORT")
BaudOpt = typer.Option(DEFAULT_BAUD, "--baud", help="baud rate of a device port (8N1)")
TimeoutOpt = typer.Option(5.0, "--timeout", help="seconds to wait for the agent's heartbeat")
KEY_HELP = ("MAVLink 2 signing key file (default: ~/.config/ada-ground/signing.key if it "
            "exists; 'none': do not sign)")
KeyOpt = typer.Option(None, "--key", envvar="ADA_KEY", help=KEY_HELP)


def resolve_port(port: str | None, argument: str | None = None) -> str:
    """The one PORT of a command from its argument and ``--port``/``ADA_PORT``."""
    if argument and port and argument != port:
        raise UsageError(f"PORT given twice: {argument!r} and --port/ADA_PORT {port!r}")
    chosen = argument or port
    if not chosen:
        raise UsageError("no PORT given: pass --port PORT (or set ADA_PORT), e.g. "
                         "--port /dev/ttyACM0 or --port 'sim://?speed=20'")
    return chosen


@contextmanager
def connected(port: str | None, baud: int = DEFAULT_BAUD, timeout_s: float = 5.0,
              record: bool = False, listeners: Sequence[Listener] = (),
              key: str | None = None) -> Iterator[Link]:
    """Open ``port`` (signing with the key ``--key`` names, see ``resolve_key``), attach
    ``listeners``, wait for the agent's HEARTBEAT, close on exit."""
    from ada_ground.station.keys import resolve_key
    from ada_ground.station.link import Link

    if not timeout_s > 0:
        raise UsageError(f"--timeout: must be more than 0 s, not {timeout_s:g} (seconds to "
                         "wait for the agent's HEARTBEAT, which comes once a second)")
    link = Link.open(resolve_port(port), baud=baud, record=record, key=resolve_key(key))
    link.listeners.extend(listeners)
    try:
        link.connect(timeout_s)
        yield link
    finally:
        link.close()
