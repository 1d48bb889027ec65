"""`ada-ground dive upload PLAN.toml|start|abort|status --port PORT`."""

from __future__ import annotations

from typing import Annotated

import typer

from ada_ground.cli._link import BaudOpt, KeyOpt, PortOpt, TimeoutOpt, connected

HELP = "Upload a plan, start, abort and watch a dive"
group = typer.Typer(help=HELP, no_args_is_help=True)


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
    with connected(port, baud, timeout, key=key) as link:
        result = ops.upload(link, values)
    for name, (old, new) in result.changed.items():
        typer.echo(f"{name} {shortest(old)} -> {shortest(new)}")
    typer.echo(f"plan {plan}: {len(result.changed)} parameters changed, "
               f"{result.unchanged} already set; read back equal")


@group.command("start")
def start(port: str | None = PortOpt, baud: int = BaudOpt, timeout: float = TimeoutOpt,
          key: str | None = KeyOpt,
          wait: Annotated[float, typer.Option(
              help="seconds to wait until the agent dives")] = 0.0) -> None:
    """Arm and start the dive."""
    from ada_ground.station import dive as ops

    with connected(port, baud, timeout, key=key) as link:
        ops.start(link, wait_diving_s=wait)
        state = link.session.state
    typer.echo(f"dive started (agent {state.name.lower() if state is not None else '?'})")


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
