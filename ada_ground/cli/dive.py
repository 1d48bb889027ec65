"""`ada-ground dive upload PLAN.toml|start|abort|status --port PORT`."""

from __future__ import annotations

from typing import Annotated

import typer

from ada_ground.cli._errors import on_interrupt
from ada_ground.cli._link import BaudOpt, KeyOpt, PortOpt, TimeoutOpt, connected
from ada_ground.cli._text import plural
from ada_ground.cli._typer import new_app

HELP = "Upload a plan, start, abort and watch a dive"
group = new_app(help=HELP)


@group.command("upload")
def upload(plan: Annotated[str, typer.Argument(
               help="a shipped plan (hold, sine, waves, hold-2017, sine-2017) or a plan file")],
           port: str | None = PortOpt, baud: int = BaudOpt,
           timeout: float = TimeoutOpt, key: str | None = KeyOpt) -> None:
    """Write a plan's setpoints, profile and gains: all of them, or none."""
    from ada_ground.sim.plan import load_plan
    from ada_ground.station import dive as ops
    from firmware_protocol.mavlink import shortest

    values = dict(load_plan(plan).params)
    with on_interrupt(f"uploading {plan}: the agent may hold some of the plan's values and "
                      f"not others; `ada-ground dive upload {plan}` again sets them all"), \
            connected(port, baud, timeout, key=key) as link:
        result = ops.upload(link, values)
    for name, (old, new) in result.changed.items():
        typer.echo(f"{name} {shortest(old)} -> {shortest(new)}")
    typer.echo(f"plan {plan}: {plural(len(result.changed), 'parameter')} changed, "
               f"{result.unchanged} already set; read back equal")


@group.command("start")
def start(port: str | None = PortOpt, baud: int = BaudOpt, timeout: float = TimeoutOpt,
          key: str | None = KeyOpt,
          wait: Annotated[float, typer.Option(
              help="seconds to wait until the agent dives")] = 0.0) -> None:
    """Arm and start the dive."""
    from ada_ground.station import dive as ops

    with on_interrupt("starting the dive: the agent may be armed or diving; `ada-ground "
                      "dive status` shows which, `ada-ground dive abort` surfaces it"), \
            connected(port, baud, timeout, key=key) as link:
        ops.start(link, wait_diving_s=wait)
        _settle(link)
        state = link.session.state
    typer.echo(_started(state))


def _settle(link, wait_s: float = 2.0) -> None:  # noqa: ANN001 (a station Link)
    """Pump until the agent's HEARTBEAT shows the start (it is sent on every change)."""
    import time

    from firmware_protocol.dive import DiveState

    end = time.monotonic() + wait_s
    while link.session.state in (None, DiveState.IDLE) and time.monotonic() < end:
        link.pump()


def _started(state: object) -> str:
    """What `dive start` says, from the state the agent reports."""
    from firmware_protocol.dive import DiveState

    if state == DiveState.ARMED:
        return ("dive started: the agent is armed and homing its membrane, it dives in a few "
                "seconds (`ada-ground dive status` shows the state)")
    if state == DiveState.DIVING:
        return "dive started: the agent is diving"
    if state in (DiveState.SURFACING, DiveState.SURFACED):
        return f"dive started; the agent is already {state.name.lower()}"  # type: ignore[union-attr]
    return "dive start accepted (the agent still reports idle; `ada-ground dive status`)"


@group.command("abort")
def abort(port: str | None = PortOpt, baud: int = BaudOpt, timeout: float = TimeoutOpt,
          key: str | None = KeyOpt) -> None:
    """Surface now."""
    from ada_ground.station import dive as ops

    with connected(port, baud, timeout, key=key) as link:
        ops.abort(link)
    typer.echo("abort sent: the agent surfaces")


@group.command("status")
def status(port: str | None = PortOpt, baud: int = BaudOpt, timeout: float = TimeoutOpt,
          key: str | None = KeyOpt) -> None:
    """Dive state, identity and the latest telemetry."""
    from ada_ground.station import dive as ops
    from firmware_protocol.mavlink import shortest
    from firmware_protocol.telemetry import SNAPSHOT_KEYS

    with connected(port, baud, timeout, key=key) as link:
        st = ops.status(link)
    typer.echo(f"state     {st.state.name.lower() if st.state is not None else '?'}"
               f"{' (armed)' if st.armed else ''}")
    if st.identity is not None:
        typer.echo(f"firmware  {st.identity.version_text}")
    for key in SNAPSHOT_KEYS:
        if key in st.telemetry:
            typer.echo(f"{key:<14}{shortest(st.telemetry[key])}")
    typer.echo(f"link      {st.stats['frames_received']} frames, "
               f"{st.stats['crc_errors']} CRC errors, {st.stats['seq_gaps']} gaps")


def register(app: typer.Typer) -> None:
    """Add `dive` to the main app."""
    app.add_typer(group, name="dive", help=HELP)
