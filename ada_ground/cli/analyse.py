"""`ada-ground analyse`: dive logs -> report.rrd, report.html and metrics.json (issue 5)."""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path
from typing import Annotated

import typer

from ada_ground.cli._errors import on_interrupt
from ada_ground.cli._typer import new_app

HELP = "Turn dive logs into the paper's analyses: report, metrics, Rerun recording"

app = new_app(help=HELP)


def rerun_executable() -> str:
    """The Rerun viewer of this environment (see ada_ground/cli/_viewer.py)."""
    from ada_ground.cli._viewer import viewer_executable

    return viewer_executable()


def open_viewer(rrd: Path) -> subprocess.Popen:
    """Spawn the native Rerun viewer on the recording (detached from this process)."""
    return subprocess.Popen([rerun_executable(), str(rrd)], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def serve_command(rrd: Path, web_port: int, grpc_port: int) -> list[str]:
    """The rerun CLI call that serves the web viewer on loopback only.

    rerun's Python serve functions bind 0.0.0.0; the CLI's ``--bind`` sets the address of
    both its web-viewer HTTP server and its gRPC proxy."""
    return [rerun_executable(), "--web-viewer", "--bind", "127.0.0.1",
            "--web-viewer-port", str(web_port), "--port", str(grpc_port), str(rrd)]


@app.command("report")
def report(
    inputs: Annotated[list[Path], typer.Argument(
        metavar="INPUT...", help="log folders, EEPROM images or text dumps")],
    out: Annotated[Path, typer.Option("--out", help="output directory")],
    label: Annotated[list[str] | None, typer.Option(
        "--label", help="group name: once for all inputs, or once per input")] = None,
    params: Annotated[Path | None, typer.Option(
        "--params", help="parameter file (JSON/TOML) for images and dumps")] = None,
    open_: Annotated[bool, typer.Option("--open", help="spawn the Rerun viewer")] = False,
    serve: Annotated[bool, typer.Option(
        "--serve", help="serve the web viewer on 127.0.0.1 until Ctrl-C")] = False,
    web_port: Annotated[int, typer.Option("--web-port", help="web viewer port")] = 9090,
    grpc_port: Annotated[int, typer.Option("--grpc-port", help="gRPC port")] = 9876,
    force: Annotated[bool, typer.Option(
        "--force", help="analyse EEPROM v1 images whose values the board cannot produce "
        "(v1 has no header or checksum; refused by default)")] = False,
) -> None:
    """Analyse INPUT... and write report.rrd, report.html and metrics.json to --out."""
    from analysis.report import run
    from analysis.terminal import print_summary

    with on_interrupt(f"analyse report: what is in {out} is whole files (each written "
                      "atomically), maybe not all three; run the command again"):
        result, written = run(inputs, out, label or (), params, force)
    print_summary(result, written.paths())
    if open_:
        open_viewer(written.rrd)
    if serve:
        typer.echo(f"serving http://127.0.0.1:{web_port} (Ctrl-C to stop)")
        serve_until_stopped(serve_command(written.rrd, web_port, grpc_port))


def serve_until_stopped(cmd: list[str]) -> None:
    """Run the web viewer in its own process group; on Ctrl-C, SIGTERM or any exit stop the
    whole group (the ``rerun`` entry script execs a child binary that must go too)."""
    proc = subprocess.Popen(cmd, start_new_session=True)

    def _stop(*_: object) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, _stop)
    try:
        proc.wait()
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, old)
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGTERM)
                proc.wait(timeout=10)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                os.killpg(proc.pid, signal.SIGKILL)


def register(main: typer.Typer) -> None:
    """Add the `analyse` group to the main app."""
    main.add_typer(app, name="analyse", help=HELP)
