"""Shared bits of the link commands: the --port option and opening a connected Link."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager

import typer

from ada_ground.station.link import Link, Listener
from firmware_protocol.mavlink import DEFAULT_BAUD

PORT_HELP = ("serial port or pyserial URL: /dev/ttyACM0, COM3, socket://127.0.0.1:5760, "
             "sim://?speed=20")
PortOpt = typer.Option(..., "--port", "-p", envvar="ADA_PORT", help=PORT_HELP)
BaudOpt = typer.Option(DEFAULT_BAUD, "--baud", help="baud rate of a device port (8N1)")
TimeoutOpt = typer.Option(5.0, "--timeout", help="seconds to wait for the agent's heartbeat")
KEY_HELP = ("MAVLink 2 signing key file (default: ~/.config/ada-ground/signing.key if it "
            "exists; 'none': do not sign)")
KeyOpt = typer.Option(None, "--key", envvar="ADA_KEY", help=KEY_HELP)


@contextmanager
def connected(port: str, baud: int = DEFAULT_BAUD, timeout_s: float = 5.0,
              record: bool = False, listeners: Sequence[Listener] = (),
              key: str | None = None) -> Iterator[Link]:
    """Open ``port`` (signing with the key ``--key`` names, see ``resolve_key``), attach
    ``listeners``, wait for the agent's HEARTBEAT, close on exit."""
    from ada_ground.station.keys import resolve_key

    link = Link.open(port, baud=baud, record=record, key=resolve_key(key))
    link.listeners.extend(listeners)
    try:
        link.connect(timeout_s)
        yield link
    finally:
        link.close()
