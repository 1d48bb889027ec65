"""`ada-ground download-logs PORT --out DIR [--erase] [--resume] [--published] [--blocks N]`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ada_ground.cli._errors import on_interrupt
from ada_ground.cli._link import (
    BaudOpt,
    KeyOpt,
    PortArg,
    PortOpt,
    connected,
    resolve_port,
)
from ada_ground.cli._text import plural

if TYPE_CHECKING:
    from ada_ground.station.download import DownloadResult

HELP = "Download the agent's logs into a log folder"


def download_logs(
    out: Annotated[Path, typer.Option("--out", "-o", help="log folder to write")],
    port_arg: Annotated[str | None, PortArg] = None,
    erase: Annotated[bool, typer.Option(
        "--erase", help="erase the logs on the agent once all are verified on disk")] = False,
    resume: Annotated[bool, typer.Option(
        "--resume", help="continue a broken download into the same --out")] = False,
    published: Annotated[bool, typer.Option(
        "--published", help="the agent runs the published firmware: record its serial dump "
        "without trying MAVLink (recognised without this flag too)")] = False,
    blocks: Annotated[int, typer.Option(
        "--blocks", help="published firmware: copies of each dump line that must agree")] = 2,
    port: str | None = PortOpt,
    baud: int = BaudOpt,
    timeout: Annotated[float | None, typer.Option(
        "--timeout", help="seconds to wait for the agent's heartbeat (default 5); for the "
        "published firmware, the longest a capture may take (default: until its blocks "
        "agree, or Ctrl-C)")] = None,
    key: str | None = KeyOpt,
) -> None:
    """List, download, verify and store every log; optionally erase them afterwards.
    An ADA running the published firmware has no MAVLink: its serial dump is recorded
    until its blocks agree, and kept as the same log folder."""
    from ada_ground.cli._capture import capture_logs
    from ada_ground.station.download import check_destination
    from ada_ground.station.errors import PublishedFirmwareError

    port = resolve_port(port, port_arg)
    check_destination(out)  # before the port is opened, not after the transfer
    if published:
        return capture_logs(port, out, baud=baud, timeout_s=timeout, blocks=blocks,
                            erase=erase, resume=resume)
    try:
        result = _download(port, out, baud, 5.0 if timeout is None else timeout, key, erase,
                           resume)
    except PublishedFirmwareError as found:
        return capture_logs(port, out, baud=baud, timeout_s=timeout, blocks=blocks,
                            erase=erase, resume=resume, found=found)
    s = result.stats
    typer.echo(f"{out}: {plural(len(result.images), 'log')}, {s['bytes']} bytes in "
               f"{s['seconds']} s, {s['retries']} re-requests, {s['link']['crc_errors']} CRC "
               "errors"
               f"{'; erased on the agent' if result.erased else ''}")


def _download(port: str, out: Path, baud: int, timeout: float, key: str | None, erase: bool,
              resume: bool) -> DownloadResult:
    """The MAVLink download with its progress bars."""
    from rich.progress import BarColumn, DownloadColumn, Progress, TextColumn, TransferSpeedColumn

    from ada_ground.station import download as ops

    with on_interrupt(lambda: _left_after_interrupt(out, port)), \
            connected(port, baud, timeout, key=key) as link, Progress(
            TextColumn("log {task.fields[log_id]}"), BarColumn(), DownloadColumn(),
            TransferSpeedColumn(), transient=False) as bar:
        tasks: dict[int, int] = {}

        def on_progress(p: ops.Progress) -> None:
            if p.log_id not in tasks:
                tasks[p.log_id] = bar.add_task("", total=p.size_bytes, log_id=p.log_id)
            bar.update(tasks[p.log_id], completed=p.received_bytes)

        return ops.download_logs(link, out, erase=erase, resume=resume,
                                 on_progress=on_progress)


def _left_after_interrupt(out: Path, port: str) -> str:
    """What an interrupted download leaves, and how to go on."""
    import shlex

    from ada_ground.station import download as ops

    if (out / "meta.json").exists():
        return f"download into {out}: the log folder was complete before Ctrl-C"
    kept = ops.partial_bytes(out)
    again = f"ada-ground download-logs {shlex.quote(port)} --out {shlex.quote(str(out))} --resume"
    if kept is None:
        return f"download into {out}: nothing was received yet; run the command again"
    return (f"download into {out}: the {kept} bytes received are kept in {out}/"
            f"{ops.PARTIAL}; `{again}` continues from them")


def register(app: typer.Typer) -> None:
    """Add `download-logs` to the main app."""
    app.command("download-logs", help=HELP)(download_logs)
