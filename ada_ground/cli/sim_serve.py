"""`ada-ground sim serve`: the simulated ADA on TCP (like SITL on 5760) and/or a pty."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Annotated

import typer

from ada_ground.errors import UsageError
from firmware_protocol.builds import PERSONALITIES

SITL_FLASH = "sitl-store.bin"  # the SITL's persistent area, beside the Python agent's file


def default_flash() -> Path:
    """Where `sim serve` keeps the agent's parameters between runs."""
    base = os.environ.get("XDG_STATE_HOME") or os.path.expanduser("~/.local/state")
    return Path(base) / "ada-ground" / "sim-params.json"


def serve(
    tcp: Annotated[str | None, typer.Option(
        help="HOST:PORT or PORT to listen on (default 127.0.0.1:5760 when no --pty)")] = None,
    pty: Annotated[bool, typer.Option("--pty", help="also open a pseudo-terminal")] = False,
    speed: Annotated[float, typer.Option(help="agent seconds per wall second")] = 1.0,
    plan: Annotated[Path | None, typer.Option(help="plan file the agent starts with")] = None,
    personality: Annotated[str | None, typer.Option(help=" | ".join(PERSONALITIES))] = None,
    seed: Annotated[int | None, typer.Option(help="random seed")] = None,
    baud: Annotated[int, typer.Option(help="pace bytes at baud/10 per second; 0: no pacing")]
    = 115200,
    flash: Annotated[str | None, typer.Option(
        help="parameter file kept across runs ('' = memory only)")] = None,
    duration: Annotated[float, typer.Option(help="stop after this many seconds (0: Ctrl-C)")]
    = 0.0,
    firmware: Annotated[str, typer.Option(
        help="python: the simulated agent; sitl: ADA's firmware core built for this host "
             "(docs/firmware.md), in lockstep with the same simulator")] = "python",
) -> None:
    """Run one simulated agent for MAVProxy, QGroundControl or another ada-ground."""
    from ada_ground.ports.endpoints import FIRMWARES, SimOptions, make_endpoint, warm_up
    from ada_ground.ports.runner import AgentRunner
    from ada_ground.ports.serve import Server, parse_tcp

    if speed <= 0:
        raise UsageError(f"--speed: must be > 0, not {speed!r}")
    if baud < 0:
        raise UsageError(f"--baud: not a valid baud rate: {baud!r}")
    address = None
    if tcp is not None or not pty:
        try:
            address = parse_tcp(tcp or "127.0.0.1:5760")
        except ValueError as exc:
            raise UsageError(f"--tcp: {exc}") from None
    if firmware not in FIRMWARES:
        raise UsageError(f"--firmware: must be one of {', '.join(FIRMWARES)}, not {firmware!r}")
    default = default_flash() if firmware == "python" else default_flash().with_name(SITL_FLASH)
    flash_path = str(default) if flash is None else (flash or None)
    opts = SimOptions(plan=str(plan) if plan else None, personality=personality, seed=seed,
                      flash=flash_path, firmware=firmware)
    responder = make_endpoint(opts)
    warm_up(responder.personality, firmware)  # loaded before the address is announced
    runner = AgentRunner(responder, speed=speed, baud=baud)
    try:
        server = Server(runner, tcp=address, pty=pty)
    except OSError as exc:
        raise UsageError(f"--tcp {tcp}: cannot listen: {exc.strerror or exc}") from None
    server.start()
    if server.tcp_address is not None:
        host, port = server.tcp_address
        typer.echo(f"tcp: {host}:{port}  (connect with socket://{host}:{port} "
                   f"or mavproxy.py --master tcp:{host}:{port})")
    if server.pty_path is not None:
        typer.echo(f"pty: {server.pty_path}")
    typer.echo(f"simulated ADA ({runner.responder.build}, speed {speed:g}, baud {baud}); "
               "Ctrl-C stops", err=True)
    sys.stdout.flush()  # the addresses are read by other programs (tests, scripts)
    end = time.monotonic() + duration if duration > 0 else None
    try:
        while end is None or time.monotonic() < end:
            time.sleep(0.05)
            if server.error is not None:
                raise UsageError(f"simulated agent stopped: {server.error!r}")
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
