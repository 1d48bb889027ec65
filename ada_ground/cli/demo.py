"""`ada-ground demo`: the whole journey on the built-in simulated ADA.

Plan upload -> dive (watched live) -> log download over a paced 115200-baud ``sim://``
link, once with the Python agent and once with ADA's own firmware built for this host
(SITL, docs/firmware.md); then the paper's experiments in batch for both controllers and
the report; then an ADA running the published sketch: its serial dump captured by
``download-logs`` and reported. Everything goes below ``--out``; nothing outside it is
touched.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ada_ground.cli._errors import on_interrupt
from ada_ground.cli._text import plural
from ada_ground.errors import UsageError

if TYPE_CHECKING:
    from rich.console import Console

HELP = "Plan upload, dive, download and report on the built-in simulated ADA"
BATCH_PLANS = ("hold", "sine", "waves", "hold-2017", "sine-2017")
CONTROLLERS = ("fl", "affl")
AGENTS = (("python", "the ground station and the simulated ADA (Python agent)"),
          ("sitl", "the same over ADA's own firmware, built for this host (SITL)"))


def _watch_dive(link, console: Console, duration_s: float) -> None:
    """Pump the link until the agent has surfaced, showing depth against setpoint."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from ada_ground.station.dive import start
    from firmware_protocol.dive import DiveState

    start(link, wait_diving_s=10.0)
    columns = (TextColumn("[bold]{task.description}"), BarColumn(),
               TextColumn("{task.fields[line]}"), TimeRemainingColumn())
    with Progress(*columns, console=console, transient=False) as bar:
        task = bar.add_task("diving", total=duration_s, line="")
        deadline = time.monotonic() + 120.0
        t0_s: float | None = None  # agent clock when the dive was first seen
        while link.session.state != DiveState.SURFACED:
            if time.monotonic() > deadline:
                raise UsageError("demo: the simulated dive did not end within 120 s")
            link.pump()
            tel = link.session.telemetry
            if "z_m" not in tel or "t_s" not in tel:
                continue
            if t0_s is None and link.session.state == DiveState.DIVING:
                t0_s = tel["t_s"]
            done = duration_s if t0_s is None else min(tel["t_s"] - t0_s, duration_s)
            line = (f"z {tel['z_m']:+.3f} m  z_d {tel.get('z_d_m', float('nan')):.3f} m  "
                    f"γ {tel.get('gamma_deg', float('nan')):+6.1f}°")
            bar.update(task, completed=done if t0_s is not None else 0.0, line=line)
        bar.update(task, completed=duration_s, description="surfaced")


def _legacy_capture(out: Path, seed: int) -> list[Path]:
    """A dive of the published build (phi = 0), saved the way its users have it: the
    2048-byte EEPROM image, and a 9600-baud serial capture of the text dump that starts
    mid-block, carries the dive's `dummy` noise and has a few corrupted characters."""
    import numpy as np

    from ada_ground.sim.batch import simulate, trial_folder
    from firmware_protocol import logfolder as lf
    from firmware_protocol import ramlog, textdump
    from firmware_protocol.builds import PUBLISHED_BUILD, PUBLISHED_PERSONALITY

    res = simulate(PUBLISHED_BUILD, personality=PUBLISHED_PERSONALITY, trials=1, seed=seed,
                   trim_sd_cm3=0.1)
    images, _ = trial_folder(res, 0)
    ram = ramlog.to_frame(ramlog.decode(images[lf.RAM_BIN]))
    block = textdump.render_block(ram["z_m"].to_numpy(), ram["gamma_deg"].to_numpy())
    text = bytearray((textdump.DUMMY_LINE * 5).encode()
                     + block[len(block) // 3:].encode() + (block * 2).encode())
    rng = np.random.default_rng(seed)
    for pos in rng.choice(len(text), size=12, replace=False):  # line noise on the cable
        text[pos] = int(rng.choice(list(b"0123456789,.-x")))
    folder = out / "legacy"
    folder.mkdir(parents=True, exist_ok=True)
    eeprom, capture = folder / "ADA_EEPROM.bin", folder / "capture-9600.txt"
    eeprom.write_bytes(images[lf.EEPROM_BIN])
    capture.write_bytes(bytes(text))
    return [eeprom, capture]


def _check_target(out: Path, overwrite: bool) -> None:
    """``out`` may be created, or replaced when it holds an earlier demo and ``overwrite``;
    a folder with anything else in it is never touched."""
    if not out.exists():
        return
    if not out.is_dir():
        raise UsageError(f"{out}: is a file, not a folder; choose another --out")
    if (out / "report" / "metrics.json").exists():
        if not overwrite:
            raise UsageError(f"{out}: already holds a demo; --overwrite replaces it (the new "
                             "one is built beside it and swapped in when complete)")
    elif any(out.iterdir()):
        raise UsageError(f"{out}: holds files that are not a demo; choose another --out")


@contextmanager
def _inside(folder: Path) -> Iterator[None]:
    """Work in ``folder``, so the report names its inputs relative to the demo folder
    (``dive-python``, ``sim/hold-fl``) and they stay right once the folder is renamed."""
    before = Path.cwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(before)


def demo(
    out: Annotated[Path, typer.Option("--out", help="output folder")] = Path("demo-out"),
    speed: Annotated[float, typer.Option("--speed", min=1.0,
                                         help="simulated seconds per wall second")] = 16.0,
    trials: Annotated[int, typer.Option("--trials", min=1, help="batch trials per plan")] = 4,
    seed: Annotated[int, typer.Option("--seed", min=0)] = 1,
    overwrite: Annotated[bool, typer.Option(
        "--overwrite", help="replace an earlier demo in --out (swapped in only once the new "
        "one is complete)")] = False,
) -> None:
    """Upload plans/hold.toml, dive, download the logs, simulate the paper's experiments
    for FL and AFFL, and write the report (report.html, report.rrd, metrics.json).
    The demo is built in OUT.partial-PID beside OUT and renamed into place at the end, so
    OUT holds a whole demo or the previous one, never half of one."""
    import shutil

    from rich.console import Console

    from ada_ground.atomic import replace_dir
    from ada_ground.cli._viewer import viewer_to_type

    _check_target(out, overwrite)
    staging = out.resolve().with_name(f"{out.resolve().name}.partial-{os.getpid()}")
    try:
        staging.mkdir(parents=True)
    except OSError as exc:
        raise UsageError(f"{out}: cannot create the output folder: {exc.strerror}") from None
    before = "the previous demo is untouched" if out.exists() else "nothing was written"
    try:
        with on_interrupt(f"demo: {out}: {before} (the unfinished one is removed)"), \
                _inside(staging):
            html, rrd = _journey(out, speed, trials, seed)
        replace_dir(staging, out)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    # soft_wrap: a command to copy is never broken over lines (rich wraps at 80 off a tty)
    Console().print(f"open {out / html} or run: {viewer_to_type()} {out / rrd}",
                    soft_wrap=True)


def _journey(shown: Path, speed: float, trials: int, seed: int) -> tuple[Path, Path]:
    """The demo, written below the current folder; ``shown`` is where it will be (for the
    lines printed). Returns the report's html and rrd, relative."""
    from rich.console import Console

    from ada_ground.cli._capture import capture_logs
    from ada_ground.sim.batch import simulate_plan, write_trials
    from ada_ground.sim.plan import load_plan
    from analysis.report import run
    from analysis.terminal import print_summary

    console = Console()
    hold = load_plan("hold")
    inputs = []
    for step, (firmware, title) in enumerate(AGENTS, 1):
        url = (f"sim://?speed={speed:g}&seed={seed}&baud=115200&firmware={firmware}"
               f"&flash=sim-flash-{firmware}.{'json' if firmware == 'python' else 'bin'}")
        console.rule(f"[bold]{step}. {title}: plan upload, dive, log download at 115200 baud")
        console.print(f"port {url}", soft_wrap=True)
        inputs.append(_link_dive(url, Path(f"dive-{firmware}"), shown, hold, console))
    console.rule("[bold]3. the paper's experiments in batch, FL and AFFL")
    for name in BATCH_PLANS:
        plan = load_plan(name)
        for ctl in CONTROLLERS:
            folder = Path("sim") / f"{name}-{ctl}"
            res = simulate_plan(plan, controller=ctl, trials=trials, seed=seed)
            write_trials(res, folder, plan, overwrite=True)
            inputs.append(folder)
            console.print(f"{shown / folder}: {plural(trials, 'dive')} ({res.personality}, "
                          f"{res.controller})")
    console.rule("[bold]4. the report")
    report, written = run(inputs, Path("report"))
    print_summary(report, [shown / p for p in written.paths()])
    console.rule("[bold]5. an ADA running the published sketch: its dump captured at the "
                 "port, and an EEPROM image")
    capture_url = f"sim://?build=published&speed={speed:g}&seed={seed}&noise=2e-5"
    console.print(f"port {capture_url}", soft_wrap=True)
    capture_logs(capture_url, Path("published-capture"), baud=0, timeout_s=300.0, blocks=2)
    legacy = [Path("published-capture"), *_legacy_capture(Path("."), seed)]
    for path in legacy[1:]:
        console.print(f"{shown / path} ({path.stat().st_size} bytes)")
    report_legacy, written_legacy = run(legacy, Path("report-legacy"))
    print_summary(report_legacy, [shown / p for p in written_legacy.paths()])
    console.rule("[bold]done")
    return written.html, written.rrd


def _link_dive(url: str, dive_dir: Path, shown: Path, plan, console: Console) -> Path:
    """Upload ``plan`` to the agent at ``url``, dive (watched), download its logs into
    ``dive_dir``; returns the folder."""
    from rich.progress import Progress

    from ada_ground.cli._link import connected
    from ada_ground.station.dive import upload
    from ada_ground.station.download import download_logs

    with connected(url, timeout_s=30.0) as link:
        ident = link.session.identity
        console.print(f"agent: {ident.version_text if ident is not None else 'no identity'}")
        values = dict(plan.params)
        result = upload(link, values)
        console.print(f"uploaded plan {plan.name}: {plural(len(result.changed), 'parameter')} "
                      f"changed, {result.unchanged} already set, all read back equal")
        _watch_dive(link, console, values.get("DIVE_DURATION", 64.0))
        with Progress(console=console) as bar:
            task = bar.add_task("downloading", total=None)

            def on_progress(p) -> None:
                bar.update(task, total=p.size_bytes, completed=p.received_bytes,
                           description=f"log {p.log_id}  {p.bytes_per_s / 1000:.1f} kB/s")

            got = download_logs(link, dive_dir, on_progress=on_progress)
    s = got.stats
    console.print(f"{shown / dive_dir}: {plural(len(got.images), 'log')}, {s['bytes']} bytes, "
                  f"{s['bytes_per_s'] / 11520:.0%} of the 115200-baud wire")
    return dive_dir


def register(app: typer.Typer) -> None:
    """Add `demo` to the main app."""
    app.command("demo", help=HELP)(demo)
