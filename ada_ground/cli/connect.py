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
    from ada_ground.station.live import History, RerunSink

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
        "--rerun", help="also stream the signals into a Rerun viewer (the one installed "
        "with ada-ground, or $ADA_RERUN_VIEWER)")] = False,
    record: Annotated[Path | None, typer.Option(
        "--record", help="write the raw MAVLink stream to FILE.tlog (MAVProxy format)")] = None,
    name: Annotated[str, typer.Option(help="trial name in Rerun entity paths")] = "",
    duration: Annotated[float, typer.Option(
        help="stop after this many seconds (0: until Ctrl-C)")] = 0.0,
    port: str | None = PortOpt,
    baud: int = BaudOpt, timeout: float = TimeoutOpt, key: str | None = KeyOpt,
) -> None:
    """Identity, dive state, depth, setpoint, error, sigma, d_hat, membrane angles, pressure,
    temperature and link statistics, refreshed live, with sparklines and a depth strip.
    An ADA running the published firmware (no MAVLink) is shown by what its text says:
    diving, surfacing, dumping."""
    from ada_ground.cli._viewer import spawn_viewer
    from ada_ground.station.errors import PublishedFirmwareError
    from ada_ground.station.live import History, TlogWriter, skip_backlog

    port = resolve_port(port, port_arg)
    viewer_url = spawn_viewer() if rerun else None  # fail before touching the port
    tlog = TlogWriter(record) if record is not None else None
    try:
        with connected(port, baud, timeout, record=tlog is not None, key=key) as link:
            history = History()
            sinks = [tlog] if tlog is not None else []
            if viewer_url is not None:
                sinks.append(_rerun_sink(link, viewer_url, name))
            skip_backlog(link)  # what piled up while connecting and setting up is not live
            link.listeners += [lambda ev: history(ev, link.session), *sinks]
            _view(link, port, duration, history)
    except PublishedFirmwareError as found:
        from ada_ground.cli._capture import watch

        watch(port, found, duration)
    finally:
        if tlog is not None:
            tlog.close()
            typer.echo(f"\nrecorded {tlog.frames} frames to {tlog.path}")


def _rerun_sink(link: Link, url: str, name: str) -> RerunSink:
    import rerun as rr

    from ada_ground.station.live import RerunSink, live_blueprint

    rec = rr.RecordingStream("ada_ground_live")
    blueprint = live_blueprint()
    rec.connect_grpc(url, default_blueprint=blueprint)
    rec.send_blueprint(blueprint)
    trial = name or time.strftime("connect-%Y%m%d-%H%M%S")
    return RerunSink(rec, link.session, trial, _controller(link))


def _view(link: Link, port: str, duration: float, history: History) -> None:
    from rich.live import Live

    from ada_ground.station.live import LinkRate, render

    started = time.monotonic()
    end = started + duration if duration > 0 else None
    rate = LinkRate()
    try:
        with Live(render(link.session, port, started, history, rate),
                  refresh_per_second=4) as live:
            next_draw = 0.0
            while end is None or time.monotonic() < end:
                link.pump()
                now = time.monotonic()
                if now >= next_draw:
                    live.update(render(link.session, port, started, history, rate))
                    next_draw = now + REFRESH_S
    except KeyboardInterrupt:  # Ctrl-C is how a live view ends
        pass


def register(app: typer.Typer) -> None:
    """Add `connect` to the main app."""
    app.command("connect", help=HELP)(connect)
