"""The published firmware at a port: `download-logs` captures its dump, `connect` watches it.

Both commands try MAVLink first; the station recognises the published firmware's text
from the bytes (``PublishedFirmwareError`` hands over the open port and what was read)
and these functions take over. ``download-logs --published`` opens the port directly.
"""

from __future__ import annotations

import time
from contextlib import suppress
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ada_ground.cli._errors import Interrupted
from ada_ground.errors import LogFolderExistsError, UsageError
from firmware_protocol.wire import DEFAULT_BAUD

if TYPE_CHECKING:
    import serial

    from ada_ground.station.capture import CaptureProgress, Recording
    from ada_ground.station.errors import PublishedFirmwareError

REFRESH_S = 0.25


class CaptureInterrupted(Interrupted):
    """Ctrl-C ended a capture before its blocks agreed (the line says so already)."""

    prefix = ""


def _port_of(port: str, baud: int, found: PublishedFirmwareError | None
             ) -> tuple[serial.SerialBase, bytes]:
    from ada_ground.station.link import open_port

    if found is not None and found.serial_port is not None:
        return found.serial_port, found.seen  # type: ignore[return-value]
    return open_port(port, baud=baud), b""


def capture_logs(port: str, out: Path, *, baud: int = DEFAULT_BAUD, timeout_s: float | None,
                 blocks: int, erase: bool = False, resume: bool = False,
                 found: PublishedFirmwareError | None = None) -> None:
    """Record the published firmware's dump at ``port`` into the log folder ``out``."""
    from rich.console import Console

    from ada_ground.station import capture
    from ada_ground.station.errors import CaptureError
    from firmware_protocol import logfolder as lf

    if not 1 <= blocks <= capture.MAX_BLOCKS:
        raise UsageError(f"--blocks: {blocks} is not allowed (allowed 1 .. {capture.MAX_BLOCKS})")
    for flag, given in (("--erase", erase), ("--resume", resume)):
        if given:
            _close(found)
            raise UsageError(f"{flag}: not for the published firmware at {port} (it takes "
                             "no commands; a capture records its dump afresh)")
    if (out / lf.META).exists():
        _close(found)
        raise LogFolderExistsError(out, "already holds a complete log folder (meta.json); "
                                   "choose another --out")
    serial_port, seen = _port_of(port, baud, found)
    console = Console(stderr=True)
    with serial_port:
        console.print(f"{port}: the published firmware (serial text, no MAVLink): recording "
                      f"its dump until {blocks} copies of each line decide it"
                      f"{f' (at most {timeout_s:g} s)' if timeout_s else ''}; Ctrl-C stops")
        rec = _record(serial_port, port, blocks, timeout_s, seen, console)
    if not rec.kept:
        line = f"{port}: {capture.refusal(rec)}"
        if rec.stopped == "interrupted":
            raise CaptureInterrupted(line)
        raise CaptureError(port, capture.refusal(rec))
    capture.write_folder(out, rec)
    _summary(out, rec)


def _record(serial_port: serial.SerialBase, port: str, blocks: int, timeout_s: float | None,
            seen: bytes, console) -> Recording:
    from rich.progress import BarColumn, Progress, TextColumn

    from ada_ground.station import capture

    columns = (TextColumn("[bold]{task.description}"), BarColumn(),
               TextColumn("{task.fields[line]}"))
    with Progress(*columns, console=console, transient=False) as bar:
        task = bar.add_task("waiting", total=2560, line="")

        def on_progress(p: CaptureProgress) -> None:
            bar.update(task, total=p.block_lines, completed=p.agreed,
                       description=_phase(p), line=_progress_line(p))

        return capture.record(serial_port, port, blocks=blocks, timeout_s=timeout_s, seen=seen,
                              on_progress=on_progress)


def _phase(p: CaptureProgress) -> str:
    if p.done:
        return "agreed"
    return {"silent": "waiting", "other": "reading"}.get(p.sketch.phase, p.sketch.phase)


def _progress_line(p: CaptureProgress) -> str:
    s = p.sketch
    if s.phase in ("diving", "surfacing") and not s.data_lines:
        return (f"{s.dummy_lines} 'dummy' ({s.dummy_hz:.0f} Hz), {s.up_lines} 'up' lines; "
                f"{p.bytes_per_s / 1000:.1f} kB/s")
    return (f"{p.agreed}/{p.block_lines} agreed · {p.blocks} blocks · {p.lines} lines · "
            f"{p.disagreeing} disagree · {p.bytes_per_s / 1000:.0f} kB/s")


def _summary(out: Path, rec: Recording) -> None:
    from ada_ground.station.capture import NO_EEPROM, stats

    st = stats(rec)
    typer.echo(f"{out}: published firmware, {st['separators']} dump blocks "
               f"({st['dump_bytes']} bytes in {st['dump_seconds']:g} s, "
               f"{st['dump_bytes_per_s'] / 1000:.1f} kB/s); {rec.block_lines} samples voted, "
               f"{st['lines_repaired']} lines repaired, {st['noise_lines_skipped']} noise "
               "lines skipped"
               f"{'' if rec.stopped == 'agreed' else f' (stopped: {rec.stopped})'}")
    typer.echo(NO_EEPROM)


def _close(found: PublishedFirmwareError | None) -> None:
    if found is not None and found.serial_port is not None:
        with suppress(Exception):
            found.serial_port.close()  # type: ignore[attr-defined]


def watch(port: str, found: PublishedFirmwareError, duration_s: float) -> None:
    """`connect` on the published firmware: what its text shows, live, until Ctrl-C."""
    import serial as pyserial
    from rich.live import Live

    from ada_ground.station.errors import LinkError
    from ada_ground.station.published import SketchMonitor, render

    serial_port, seen = _port_of(port, DEFAULT_BAUD, found)
    started = time.monotonic()
    monitor = SketchMonitor(started)
    monitor.feed(seen, started)
    end = started + duration_s if duration_s > 0 else None
    with serial_port, suppress(KeyboardInterrupt), Live(
            render(monitor.view(started), port), refresh_per_second=4) as live:
        next_draw = 0.0
        while end is None or time.monotonic() < end:
            try:
                n = serial_port.in_waiting
                data = serial_port.read(n if n > 0 else 1)
            except (OSError, pyserial.SerialException) as exc:
                raise LinkError(port, f"port failed: {exc}") from None
            now = time.monotonic()
            monitor.feed(data, now)
            if now >= next_draw:
                live.update(render(monitor.view(now), port))
                next_draw = now + REFRESH_S
