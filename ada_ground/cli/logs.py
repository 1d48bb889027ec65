"""`ada-ground download-logs PORT --out DIR [--erase] [--resume]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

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

HELP = "Download the agent's logs into a log folder"


def download_logs(
    out: Annotated[Path, typer.Option("--out", "-o", help="log folder to write")],
    port_arg: Annotated[str | None, PortArg] = None,
    erase: Annotated[bool, typer.Option(
        "--erase", help="erase the logs on the agent once all are verified on disk")] = False,
    resume: Annotated[bool, typer.Option(
        "--resume", help="continue a broken download into the same --out")] = False,
    port: str | None = PortOpt,
    baud: int = BaudOpt, timeout: float = TimeoutOpt, key: str | None = KeyOpt,
) -> None:
    """List, download, verify and store every log; optionally erase them afterwards."""
    from rich.progress import BarColumn, DownloadColumn, Progress, TextColumn, TransferSpeedColumn

    from ada_ground.station import download as ops

    port = resolve_port(port, port_arg)
    with connected(port, baud, timeout, key=key) as link, Progress(
            TextColumn("log {task.fields[log_id]}"), BarColumn(), DownloadColumn(),
            TransferSpeedColumn(), transient=False) as bar:
        tasks: dict[int, int] = {}

        def on_progress(p: ops.Progress) -> None:
            if p.log_id not in tasks:
                tasks[p.log_id] = bar.add_task("", total=p.size_bytes, log_id=p.log_id)
            bar.update(tasks[p.log_id], completed=p.received_bytes)

        result = ops.download_logs(link, out, erase=erase, resume=resume,
                                   on_progress=on_progress)
    s = result.stats
    typer.echo(f"{out}: {len(result.images)} logs, {s['bytes']} bytes in {s['seconds']} s, "
               f"{s['retries']} re-requests, {s['link']['crc_errors']} CRC errors"
               f"{'; erased on the agent' if result.erased else ''}")


def register(app: typer.Typer) -> None:
    """Add `download-logs` to the main app."""
    app.command("download-logs", help=HELP)(download_logs)
