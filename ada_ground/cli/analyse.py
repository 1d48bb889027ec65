"""`ada-ground analyse`: dive logs -> report.rrd, report.html and metrics.json."""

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
    sim: Annotated[Path | None, typer.Option(
        "--sim", help="plant file (analyse identify): add the fitted simulator's dive "
        "beside each measured one and report the residual")] = None,
) -> None:
    """Analyse INPUT... and write report.rrd, report.html and metrics.json to --out."""
    from analysis.report import run
    from analysis.terminal import print_summary

    companions = None
    if sim is not None:
        from ada_ground.experiments.fitted import fitted_trials
        from ada_ground.sim.plantfile import load as load_plant

        plant_file = load_plant(sim)
        companions = lambda trials: fitted_trials(trials, plant_file)  # noqa: E731
    with on_interrupt(f"analyse report: what is in {out} is whole files (each written "
                      "atomically), maybe not all three; run the command again"):
        result, written = run(inputs, out, label or (), params, force, companions)
    print_summary(result, written.paths())
    if open_:
        open_viewer(written.rrd)
    if serve:
        typer.echo(f"serving http://127.0.0.1:{web_port} (Ctrl-C to stop)")
        serve_until_stopped(serve_command(written.rrd, web_port, grpc_port))


@app.command("identify")
def identify(
    inputs: Annotated[list[Path], typer.Argument(
        metavar="INPUT...", help="dives of one agent: log folders, EEPROM images or dumps")],
    out: Annotated[Path, typer.Option("--out", help="plant file to write (TOML)")],
    params: Annotated[Path | None, typer.Option(
        "--params", help="parameter file (JSON/TOML) for images and dumps")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="replace --out")] = False,
) -> None:
    """Estimate the plant the dives reveal (trim, drag, added mass, step rate, sensor
    noise level and colour, pressure zero), each ± one standard deviation, and write a
    plant file that `sim run --plant` and `analyse report --sim` accept."""
    from dataclasses import asdict

    from rich.console import Console
    from rich.table import Table

    from ada_ground.atomic import write_atomic
    from ada_ground.errors import UsageError
    from ada_ground.sim import plantfile
    from ada_ground.sim.plant import PlantConfig
    from analysis.identify import identify as run_identify
    from analysis.identify import priors_from
    from analysis.inputs import load_inputs

    if out.exists() and not overwrite:
        raise UsageError(f"--out {out}: exists (give --overwrite to replace it)")
    trials = load_inputs(inputs, (), params)
    idf = run_identify(trials, priors_from(asdict(PlantConfig())))
    est = idf.estimates()
    plant = {k: e.value for k, e in est.items() if k != "ACT_STEP_RATE"
             and e.value == e.value}
    plant, notes = plantfile.clip_to_ranges(plant)
    gains = {} if est["ACT_STEP_RATE"].value != est["ACT_STEP_RATE"].value else {
        "ACT_STEP_RATE": round(est["ACT_STEP_RATE"].value, 1)}
    pf = plantfile.PlantFile(plant, gains, {k: e.sd for k, e in est.items()}, {
        "dives": idf.dives, "samples": idf.samples, "personality": idf.personality,
        "inputs": [str(p) for p in inputs], "residual_rms_n": idf.residual_rms_n,
        "step_rate_lower_steps_s": idf.step_rate_lower_steps_s,
        "notes": [*idf.notes, *notes, *(f"{k}: {e.note}" for k, e in est.items() if e.note)]})
    try:
        write_atomic(out, plantfile.dumps(pf).encode())
    except OSError as exc:
        raise UsageError(f"--out {out}: cannot write: {exc.strerror or exc}") from None
    table = Table(title=f"plant identified from {idf.dives} dive(s) ({idf.personality})")
    for col in ("figure", "estimate", "± 1 sd", "from"):
        table.add_column(col)
    for k, e in est.items():
        table.add_row(k, f"{e.value:.4g}", f"{e.sd:.2g}", e.note)
    Console(width=120).print(table)
    typer.echo(f"wrote {out}")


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
