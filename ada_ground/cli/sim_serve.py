"""`ada-ground sim serve`: the simulated ADA on TCP (like SITL on 5760) and/or a pty.

Flash: like a device, the served agent keeps its parameters (and a signing key) across
runs in a file. By default each address has its own file
(``$XDG_STATE_HOME/ada-ground/sim-flash/tcp-127.0.0.1-5760.json``, ``pty.json`` for a
pty-only server), claimed by the running server: a second server that would use the same
default takes ``...-2.json``. Two servers share a file only when both are given it with
``--flash``. The banner says which file and what it restored.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ada_ground.cli._text import plural
from ada_ground.errors import UsageError
from firmware_protocol.builds import PERSONALITIES

if TYPE_CHECKING:
    from ada_ground.ports.flash import FlashLock
    from ada_ground.ports.runner import AgentRunner
    from ada_ground.ports.serve import Server

FLASH_HELP = ("parameter file kept across runs, like the agent's flash [default: one per "
              "address, ~/.local/state/ada-ground/sim-flash/tcp-HOST-PORT.json or pty.json; "
              "'' = memory only, nothing kept]")


def flash_dir() -> Path:
    """Where `sim serve` keeps its default flash files."""
    base = os.environ.get("XDG_STATE_HOME") or os.path.expanduser("~/.local/state")
    return Path(base) / "ada-ground" / "sim-flash"


def default_flash(address: tuple[str, int] | None, firmware: str = "python") -> Path:
    """The default flash file of a server on ``address`` (None: pty only); the SITL
    firmware's persistent area is a binary image (``sitl-NAME.bin``)."""
    name = f"tcp-{address[0]}-{address[1]}" if address is not None else "pty"
    return flash_dir() / (f"{name}.json" if firmware == "python" else f"sitl-{name}.bin")


def claim_flash(path: Path, explicit: bool) -> tuple[Path, FlashLock | None, str]:
    """The flash file this server uses, its claim, and a note for the banner. A default
    that another running server holds moves on to ``NAME-2.json``, ``NAME-3.json``...;
    a file named with --flash is used even if shared (the user asked for it)."""
    from ada_ground.ports.flash import FlashLock

    for n in range(1, 100):
        candidate = path if n == 1 else path.with_name(f"{path.stem}-{n}{path.suffix}")
        lock = FlashLock(candidate)
        if lock.acquire():
            moved = "" if n == 1 else f" ({path.name} is in use by another sim serve)"
            return candidate, lock, moved
        if explicit:
            return path, None, (f" (shared with another sim serve, pid {lock.holder() or '?'},"
                                " as --flash asked)")
    raise UsageError(f"--flash: {path} and 98 siblings are in use by other servers")


def flash_banner(where: str, restored: dict[str, float], factory: dict[str, float],
                 keyed: bool) -> str:
    """``flash: WHERE, restored ...`` for the served agent."""
    from firmware_protocol.mavlink import shortest

    changed = {k: v for k, v in restored.items() if factory.get(k) != v}
    if not changed:
        what = "factory parameters"
    else:
        shown = ", ".join(f"{k} {shortest(v)}" for k, v in list(changed.items())[:6])
        more = f" and {len(changed) - 6} more" if len(changed) > 6 else ""
        what = (f"restored {plural(len(changed), 'parameter')} changed from the factory "
                f"values: {shown}{more}")
    key = "; a signing key (unsigned commands are refused)" if keyed else ""
    return f"flash: {where}: {what}{key}"


def serve(
    tcp: Annotated[str | None, typer.Option(
        help="HOST:PORT or PORT to listen on, also tcp:HOST:PORT [default: 127.0.0.1:5760 "
             "unless --pty alone]")] = None,
    pty: Annotated[bool, typer.Option(
        "--pty", help="open a pseudo-terminal (alone: no TCP; with --tcp: both)")] = False,
    speed: Annotated[float, typer.Option(help="agent seconds per wall second")] = 1.0,
    plan: Annotated[Path | None, typer.Option(
        help="plan file the agent starts with [default: the factory parameters]")] = None,
    personality: Annotated[str | None, typer.Option(
        help=" | ".join(PERSONALITIES) + " [default: the plan's, else paper]")] = None,
    seed: Annotated[int | None, typer.Option(
        help="random seed [default: the plan's, else 0]")] = None,
    baud: Annotated[int | None, typer.Option(
        help="pace bytes at baud/10 per second; 0: no pacing [default: 115200; for "
        "--build published 0: USB serial, as fast as the reader reads]")] = None,
    flash: Annotated[str | None, typer.Option(help=FLASH_HELP, show_default=False)] = None,
    duration: Annotated[float, typer.Option(help="stop after this many seconds (0: Ctrl-C)")]
    = 0.0,
    firmware: Annotated[str, typer.Option(
        help="python: the simulated agent; sitl: ADA's firmware core built for this host "
             "(docs/firmware.md), in lockstep with the same simulator")] = "python",
    build: Annotated[str | None, typer.Option(
        help="'published': an ADA running the published sketch (its serial text, no "
        "MAVLink)")] = None,
    noise: Annotated[float, typer.Option(
        help="--build published: fraction of the dump's characters corrupted")] = 0.0,
    join: Annotated[int | None, typer.Option(
        help="--build published: the port carries the dump from this byte on (nothing "
        "before)")] = None,
) -> None:
    """Run one simulated agent for MAVProxy, QGroundControl or another ada-ground.
    Stop it with Ctrl-C (or, when started with `&`, `kill %1` or `kill $!`)."""
    from dataclasses import replace

    from ada_ground.ports.endpoints import FIRMWARES, SimOptions, make_endpoint, warm_up
    from ada_ground.ports.runner import AgentRunner
    from ada_ground.ports.serve import Server, parse_tcp

    if speed <= 0:
        raise UsageError(f"--speed: must be > 0, not {speed!r}")
    if build is None and (noise or join is not None):
        raise UsageError("--noise, --join: options of --build published")
    baud = (115200 if build is None else 0) if baud is None else baud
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
    lock = None
    note = ""
    flash_path: str | None = None
    if flash != "" and build is None:  # the published sketch's constants are compiled in
        wanted = default_flash(address, firmware) if flash is None \
            else Path(os.path.expanduser(flash))
        chosen, lock, note = claim_flash(wanted, explicit=flash is not None)
        flash_path = str(chosen)
    opts = SimOptions(plan=str(plan) if plan else None, personality=personality, seed=seed,
                      flash=flash_path, firmware=firmware, build=build, noise=noise,
                      join_bytes=join)
    try:
        responder = make_endpoint(opts)
        factory = make_endpoint(replace(opts, flash=None)).params if build is None else {}
        warm_up(responder.personality, firmware)  # loaded before the address is announced
        runner = AgentRunner(responder, speed=speed, baud=baud)
        try:
            server = Server(runner, tcp=address, pty=pty)
        except OSError as exc:
            raise UsageError(f"--tcp {tcp}: cannot listen: {exc.strerror or exc}") from None
        server.start()
        _announce(server, runner, speed, baud,
                  "flash: none (the published sketch's constants are compiled in)"
                  if build is not None else
                  flash_banner(f"{flash_path}{note}" if flash_path else
                               "memory only (nothing is kept after the server stops)",
                               dict(responder.params), dict(factory),
                               getattr(responder, "signing", False)))
        _run(server, duration)
    finally:
        if lock is not None:
            lock.release()


def _announce(server: Server, runner: AgentRunner, speed: float, baud: int,
              flash_line: str) -> None:
    """The addresses on stdout (read by programs), the rest on stderr."""
    if server.tcp_address is not None:
        host, port = server.tcp_address
        typer.echo(f"tcp: {host}:{port}  (connect with tcp:{host}:{port} or "
                   f"socket://{host}:{port}; mavproxy.py --master tcp:{host}:{port})")
    if server.pty_path is not None:
        typer.echo(f"pty: {server.pty_path}")
    typer.echo(flash_line, err=True)
    link = "USB serial" if runner.flow_control else f"baud {baud}"
    typer.echo(f"simulated ADA ({runner.responder.build}, speed {speed:g}, {link}); "
               "Ctrl-C stops it", err=True)
    sys.stdout.flush()  # the addresses are read by other programs (tests, scripts)


def _run(server: Server, duration: float) -> None:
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
