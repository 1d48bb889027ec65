"""`ada-ground params list|get|set|load|save|diff --port PORT`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ada_ground.cli._errors import on_interrupt
from ada_ground.cli._link import BaudOpt, KeyOpt, PortOpt, TimeoutOpt, connected
from ada_ground.cli._text import plural
from ada_ground.cli._typer import new_app
from firmware_protocol.params import BY_NAME, allowed, spec

if TYPE_CHECKING:
    from rich.table import Table

HELP = "List, get, set, load, save and diff the agent's parameters"
group = new_app(help=HELP)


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
    """Read every parameter from the agent; without a PORT, show the table's names,
    defaults and ranges."""
    from rich.console import Console

    from ada_ground.station import params as ops
    from firmware_protocol.params import defaults

    if port is None:
        Console().print(_table(defaults()))
        typer.echo("(the table's defaults: pass --port PORT or set ADA_PORT to read an agent)",
                   err=True)
        return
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
    with on_interrupt(f"setting {p.name}: the agent may hold the old or the new value; "
                      f"`ada-ground params get {p.name}` shows which"), \
            connected(port, baud, timeout, key=key) as link:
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
    with on_interrupt(f"loading {file}: the agent may hold some of its values and not "
                      f"others; `ada-ground params diff {file}` shows which, `params load` "
                      "again sets them all"), \
            connected(port, baud, timeout, key=key) as link:
        result = dive_ops.upload(link, values)
    for name, (old, new) in result.changed.items():
        typer.echo(f"{name} {shortest(old)} -> {shortest(new)}")
    typer.echo(f"loaded {plural(len(values), 'parameter')} from {file} "
               f"({len(result.changed)} changed)")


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
    typer.echo(f"{len(diffs)} of {plural(len(file_values), 'parameter')} "
               f"{'differs' if len(diffs) == 1 else 'differ'}")


def register(app: typer.Typer) -> None:
    """Add `params` to the main app."""
    app.add_typer(group, name="params", help=HELP)
