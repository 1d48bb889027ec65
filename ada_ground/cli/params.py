"""`ada-ground params list|get|set|load|save|diff --port PORT`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ada_ground.cli._link import BaudOpt, KeyOpt, PortOpt, TimeoutOpt, connected
from firmware_protocol.params import BY_NAME, allowed, spec

if TYPE_CHECKING:
    from rich.table import Table

HELP = "List, get, set, load, save and diff the agent's parameters"
group = typer.Typer(help=HELP, no_args_is_help=True)


def _table(values: dict[str, float]) -> Table:
    from rich.table import Table

    from firmware_protocol.mavlink import shortest

    t = Table(box=None, pad_edge=False)
    for col in ("name", "value", "unit", "allowed", "doc"):
        t.add_column(col)
    for name, v in values.items():
        p = BY_NAME.get(name)
        t.add_row(name, shortest(v), p.unit if p else "", allowed(p) if p else "",
                  p.doc if p else "(not in our table)")
    return t


@group.command("list")
def list_(port: str | None = PortOpt, baud: int = BaudOpt, timeout: float = TimeoutOpt,
          key: str | None = KeyOpt) -> None:
    """Read every parameter from the agent."""
    from rich.console import Console

    from ada_ground.station import params as ops

    with connected(port, baud, timeout, key=key) as link:
        values = ops.fetch_all(link)
    Console().print(_table(values))


@group.command("get")
def get(name: str, port: str | None = PortOpt, baud: int = BaudOpt,
        timeout: float = TimeoutOpt, key: str | None = KeyOpt) -> None:
    """Read one parameter."""
    from ada_ground.station import params as ops
    from firmware_protocol.mavlink import shortest

    name = spec(name.upper()).name
    with connected(port, baud, timeout, key=key) as link:
        value = ops.get(link, name)
    typer.echo(f"{name} {shortest(value)}")


@group.command("set")
def set_(name: str, value: float, port: str | None = PortOpt, baud: int = BaudOpt,
         timeout: float = TimeoutOpt, key: str | None = KeyOpt) -> None:
    """Set one parameter (checked against the table, confirmed by the agent's echo)."""
    from ada_ground.station import params as ops
    from firmware_protocol.mavlink import shortest

    p = spec(name.upper())
    p.check(value)  # before the port is even opened
    with connected(port, baud, timeout, key=key) as link:
        got = ops.set_one(link, p.name, value)
    typer.echo(f"{p.name} {shortest(got)}")


@group.command("save")
def save(file: Path, port: str | None = PortOpt, baud: int = BaudOpt,
         timeout: float = TimeoutOpt, key: str | None = KeyOpt) -> None:
    """Write every parameter to FILE (MAVProxy/QGroundControl format)."""
    from ada_ground.station import params as ops

    with connected(port, baud, timeout, key=key) as link:
        values = ops.fetch_all(link)
    ops.write_file(file, values)
    typer.echo(f"saved {len(values)} parameters to {file}")


@group.command("load")
def load(file: Path, port: str | None = PortOpt, baud: int = BaudOpt,
         timeout: float = TimeoutOpt, key: str | None = KeyOpt) -> None:
    """Set the parameters in FILE, all or none (rolled back if one fails)."""
    from ada_ground.station import dive as dive_ops
    from ada_ground.station import params as ops
    from firmware_protocol.mavlink import shortest

    values = ops.read_file(file)
    with connected(port, baud, timeout, key=key) as link:
        result = dive_ops.upload(link, values)
    for name, (old, new) in result.changed.items():
        typer.echo(f"{name} {shortest(old)} -> {shortest(new)}")
    typer.echo(f"loaded {len(values)} parameters from {file} ({len(result.changed)} changed)")


@group.command("diff")
def diff(file: Path, port: str | None = PortOpt, baud: int = BaudOpt,
         timeout: float = TimeoutOpt, key: str | None = KeyOpt) -> None:
    """Show the parameters whose agent value differs from FILE."""
    from ada_ground.station import params as ops
    from firmware_protocol.mavlink import shortest

    file_values = ops.read_file(file)
    with connected(port, baud, timeout, key=key) as link:
        values = ops.fetch_all(link)
    diffs = ops.diff(values, file_values)
    for d in diffs:
        a = shortest(d.agent) if d.agent is not None else "-"
        typer.echo(f"{d.name:<16} agent {a:<12} file {shortest(d.file or 0.0)}")
    typer.echo(f"{len(diffs)} of {len(file_values)} parameters differ")


def register(app: typer.Typer) -> None:
    """Add `params` to the main app."""
    app.add_typer(group, name="params", help=HELP)
