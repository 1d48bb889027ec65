"""`ada-ground connect PORT [--rerun] [--record FILE.tlog]`: live view until Ctrl-C."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ada_ground.cli._link import (
    BaudOpt,
    KeyOpt,
    PortArg,
    PortOpt,
    TimeoutOpt,
    connected,
    resolve_port,
)

if TYPE_CHECKING:
    from ada_ground.station.link import Link

HELP = "Live view of an agent on PORT"
REFRESH_S = 0.25


def _controller(link: Link) -> str:
    from ada_ground.station import params as param_ops

    try:
        return "AFFL" if int(param_ops.get(link, "CTRL_KIND")) == 1 else "FL"
    except Exception:  # the view works without it
        return "unknown"


def connect(
    port_arg: Annotated[str | None, PortArg] = None,
    rerun: Annotated[bool, typer.Option(
        "--rerun", help="also stream the signals into a spawned Rerun viewer")] = False,
    record: Annotated[Path | None, typer.Option(
        "--record", help="write the raw MAVLink stream to FILE.tlog (MAVProxy format)")] = None,
    name: Annotated[str, typer.Option(help="trial name in Rerun entity paths")] = "",
    duration: Annotated[float, typer.Option(
        help="stop after this many seconds (0: until Ctrl-C)")] = 0.0,
    port: str | None = PortOpt,
    baud: int = BaudOpt, timeout: float = TimeoutOpt, key: str | None = KeyOpt,
) -> None:
    """Identity, dive state, depth, setpoint, error, sigma, d_hat, membrane angles, pressure,
    temperature and link statistics, refreshed live."""
    from ada_ground.station.live import RerunSink, TlogWriter

    port = resolve_port(port, port_arg)
    tlog = TlogWriter(record) if record is not None else None
    try:
        with connected(port, baud, timeout, record=tlog is not None, key=key,
                       listeners=[tlog] if tlog is not None else []) as link:
            if rerun:
                import rerun as rr

                rec = rr.RecordingStream("ada_ground_live")
                rec.spawn()
                trial = name or time.strftime("connect-%Y%m%d-%H%M%S")
                link.listeners.append(RerunSink(rec, link.session, trial, _controller(link)))
            _view(link, port, duration)
    finally:
        if tlog is not None:
            tlog.close()
            typer.echo(f"\nrecorded {tlog.frames} frames to {tlog.path}")


def _view(link: Link, port: str, duration: float) -> None:
    from rich.live import Live

    from ada_ground.station.live import render

    started = time.monotonic()
    end = started + duration if duration > 0 else None
    try:
        with Live(render(link.session, port, started), refresh_per_second=4) as live:
            next_draw = 0.0
            while end is None or time.monotonic() < end:
                link.pump()
                now = time.monotonic()
                if now >= next_draw:
                    live.update(render(link.session, port, started))
                    next_draw = now + REFRESH_S
    except KeyboardInterrupt:  # Ctrl-C is how a live view ends
        pass


def register(app: typer.Typer) -> None:
    """Add `connect` to the main app."""
    app.command("connect", help=HELP)(connect)
